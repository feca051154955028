//! Gray images: the detector's input and the renderer's output.
//!
//! **Pixel convention** (OpenCV's): pixel (x, y) is the sample at the *centre* of the pixel, so
//! integer coordinates are pixel centres; x right, y down. Files are decoded with the `image`
//! crate (PNG, JPEG, TIFF, PGM/PPM), colour converted to luma with the BT.601 weights
//! (0.299 R + 0.587 G + 0.114 B, alpha ignored: what OpenCV's `cvtColor` and JPEG's Y give,
//! so a colour photo reads as OpenCV's detector sees it; the `image` crate's own conversion
//! uses BT.709's), and 16-bit data (thermal
//! radiometric images) stretched to 8 bits between its k-th coldest and k-th hottest sample
//! ([`radiometric::stretch_u16`], k = 0.02 % of the pixels): the same view the radiometric
//! reader gives, so a small hot marker (a few hundred pixels at 5 m) keeps its contrast, where
//! clipping the hottest 1 % of the frame would saturate it.
//!
//! Thermal images have two more readers: [`read_radiometric`] keeps a 16-bit frame's counts
//! (a [`radiometric::RadiometricScale`] turns them into temperatures), and [`read_palette`]
//! maps a palette-coloured image back to hot-is-bright levels through [`palette::Palette`].

use crate::formats::{palette, radiometric};
use crate::model::image::{Gray8, Gray16, MAX_PIXELS};
use thiserror::Error;

/// Why an image could not be read.
#[derive(Debug, Error)]
pub enum ImageError {
    /// The file could not be opened or decoded.
    #[error("{path}: {reason}")]
    Decode {
        /// The file.
        path: String,
        /// What failed.
        reason: String,
    },
    /// The image has a zero side or too many pixels.
    #[error("{path}: {width}x{height} pixels; allowed 2x2 up to {MAX_PIXELS} pixels")]
    Size {
        /// The file.
        path: String,
        /// Width (px).
        width: u32,
        /// Height (px).
        height: u32,
    },
}

/// Reads an image file as 8-bit gray (colour → luma; 16-bit → [`radiometric::stretch_u16`]).
pub fn read_gray(path: &std::path::Path) -> Result<Gray8, ImageError> {
    Ok(from_dynamic(read_image(path)?))
}

/// Reads a 16-bit one-channel image (PNG or TIFF) keeping its counts, for a radiometric
/// thermal frame; any other pixel format is refused (an 8-bit image has lost its temperatures).
pub fn read_radiometric(path: &std::path::Path) -> Result<Gray16, ImageError> {
    match read_image(path)? {
        image::DynamicImage::ImageLuma16(img) => Ok(Gray16 {
            width: img.width(),
            height: img.height(),
            data: img.into_raw(),
        }),
        other => Err(ImageError::Decode {
            path: path.display().to_string(),
            reason: format!(
                "a radiometric image must be 16-bit gray (one channel); this one is {:?}",
                other.color()
            ),
        }),
    }
}

/// Reads a palette-coloured thermal image as hot-is-bright 8-bit levels: every pixel is
/// mapped to the level of the nearest colour in `palette`'s table (black-hot inverts).
pub fn read_palette(
    path: &std::path::Path,
    palette: palette::Palette,
) -> Result<Gray8, ImageError> {
    let img = read_image(path)?.to_rgb8();
    let (width, height) = img.dimensions();
    Ok(Gray8 {
        width,
        height,
        data: palette.levels(img.as_raw()),
    })
}

/// Decodes an image file, refusing sizes outside 2 × 2 ..= [`MAX_PIXELS`] before allocating.
pub fn read_image(path: &std::path::Path) -> Result<image::DynamicImage, ImageError> {
    let name = path.display().to_string();
    let decode = |reason: String| ImageError::Decode {
        path: name.clone(),
        reason,
    };
    let reader = image::ImageReader::open(path)
        .map_err(|e| decode(e.to_string()))?
        .with_guessed_format()
        .map_err(|e| decode(e.to_string()))?;
    let (width, height) = reader
        .into_dimensions()
        .map_err(|e| decode(decode_reason(&e)))?;
    if width < 2 || height < 2 || u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(ImageError::Size {
            path: name,
            width,
            height,
        });
    }
    let mut reader = image::ImageReader::open(path)
        .map_err(|e| decode(e.to_string()))?
        .with_guessed_format()
        .map_err(|e| decode(e.to_string()))?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(MAX_PIXELS * 8);
    reader.limits(limits);
    let format = reader.format();
    let decoded = reader.decode().map_err(|e| decode(decode_reason(&e)))?;
    if format == Some(image::ImageFormat::Jpeg) {
        let bytes = std::fs::read(path).map_err(|e| decode(e.to_string()))?;
        if !jpeg_is_whole(&bytes) {
            // The decoder fills what is missing with gray and says nothing; a detection in
            // such a frame would be a detection in made-up pixels.
            return Err(decode(
                "damaged JPEG: the file ends before its end-of-image marker (truncated); allowed: whole files".to_string(),
            ));
        }
    }
    Ok(decoded)
}

/// One line naming what failed and, where a format is not read, what is: the `image` crate's
/// messages end with a blank line (JPEG), name colour types by their codes (TIFF) or only say
/// "failed to fill whole buffer" (a truncated PGM or TIFF).
fn decode_reason(e: &image::ImageError) -> String {
    let one_line = |text: String| {
        text.split('\n')
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join("; ")
    };
    match e {
        image::ImageError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            "damaged image: the file ends before its pixel data does (truncated)".to_string()
        }
        image::ImageError::Unsupported(_) => one_line(format!(
            "{e}; allowed: 8- or 16-bit (TIFF also 32-bit float) gray, gray+alpha, RGB or RGBA (PNG, JPEG, TIFF, PGM/PPM)"
        )),
        _ => one_line(e.to_string()),
    }
}

/// Whether a JPEG file runs to its end-of-image marker: its segments walked from the start
/// (lengths skipped, so an EXIF thumbnail's own end marker is not taken for the image's), and
/// each scan's entropy-coded data to the next marker (`FF` followed by anything but a stuffed
/// `00` or a restart marker `D0`-`D7`).
pub fn jpeg_is_whole(bytes: &[u8]) -> bool {
    if bytes.len() < 4 || bytes[0] != 0xFF || bytes[1] != 0xD8 {
        return false;
    }
    let mut at = 2;
    loop {
        // Markers may be padded with extra FF bytes.
        while at < bytes.len() && bytes[at] == 0xFF && bytes.get(at + 1) == Some(&0xFF) {
            at += 1;
        }
        let (Some(&0xFF), Some(&marker)) = (bytes.get(at), bytes.get(at + 1)) else {
            return false;
        };
        at += 2;
        match marker {
            0xD9 => return true,
            0x01 | 0xD0..=0xD7 => continue,
            _ => {}
        }
        let Some(len) = bytes
            .get(at..at + 2)
            .map(|b| usize::from(u16::from_be_bytes([b[0], b[1]])))
        else {
            return false;
        };
        if len < 2 {
            return false;
        }
        at += len;
        if marker == 0xDA {
            // Entropy-coded data up to the next marker.
            loop {
                let Some(k) = memchr::memchr(0xFF, bytes.get(at..).unwrap_or(&[])) else {
                    return false;
                };
                at += k;
                match bytes.get(at + 1) {
                    None => return false,
                    Some(0x00 | 0xD0..=0xD7) => at += 2,
                    Some(_) => break,
                }
            }
        }
    }
}

/// Converts a decoded image to 8-bit gray.
pub fn from_dynamic(decoded: image::DynamicImage) -> Gray8 {
    use image::DynamicImage as D;
    match decoded {
        D::ImageLuma16(img) => {
            let (w, h) = img.dimensions();
            radiometric::stretch_u16(w, h, img.as_raw(), 1.0, false)
        }
        D::ImageLumaA16(img) => {
            let (w, h) = img.dimensions();
            let luma: Vec<u16> = img.pixels().map(|p| p.0[0]).collect();
            radiometric::stretch_u16(w, h, &luma, 1.0, false)
        }
        D::ImageRgb16(_) | D::ImageRgba16(_) => {
            let img = decoded.to_rgb16();
            let (w, h) = img.dimensions();
            let luma: Vec<u16> = img
                .pixels()
                .map(|p| bt601(p.0.map(u32::from)) as u16)
                .collect();
            radiometric::stretch_u16(w, h, &luma, 1.0, false)
        }
        D::ImageLuma8(img) => {
            let (w, h) = img.dimensions();
            Gray8 {
                width: w,
                height: h,
                data: img.into_raw(),
            }
        }
        D::ImageLumaA8(img) => {
            let (w, h) = img.dimensions();
            Gray8 {
                width: w,
                height: h,
                data: img.pixels().map(|p| p.0[0]).collect(),
            }
        }
        other => {
            let img = other.to_rgb8();
            let (w, h) = img.dimensions();
            Gray8 {
                width: w,
                height: h,
                data: img
                    .pixels()
                    .map(|p| bt601(p.0.map(u32::from)) as u8)
                    .collect(),
            }
        }
    }
}

/// BT.601 luma of an RGB triple, rounded: (299 R + 587 G + 114 B) / 1000.
fn bt601([r, g, b]: [u32; 3]) -> u32 {
    (299 * r + 587 * g + 114 * b + 500) / 1000
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_sampling_uses_pixel_centres() {
        let img = Gray8 {
            width: 2,
            height: 1,
            data: vec![0, 100],
        };
        assert_eq!(img.sample(0.0, 0.0), 0.0);
        assert_eq!(img.sample(1.0, 0.0), 100.0);
        assert_eq!(img.sample(0.5, 0.0), 50.0);
        assert_eq!(img.sample(-3.0, 0.0), 0.0, "clamped");
    }

    #[test]
    fn colour_is_converted_with_the_bt601_weights_as_opencv_does() {
        // OpenCV 5.1: cv2.cvtColor of these BGR pixels to gray gives 76, 150, 29, 128 and 0.
        let rgb = image::RgbaImage::from_raw(
            5,
            1,
            vec![
                255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 128, 128, 128, 0, 0, 0, 0, 255,
            ],
        )
        .unwrap();
        let g = from_dynamic(image::DynamicImage::ImageRgba8(rgb.clone()));
        assert_eq!(g.data, vec![76, 150, 29, 128, 0]);
        let rgb8 = image::DynamicImage::ImageRgba8(rgb).to_rgb8();
        let g = from_dynamic(image::DynamicImage::ImageRgb8(rgb8));
        assert_eq!(g.data, vec![76, 150, 29, 128, 0]);
    }

    #[test]
    fn a_sixteen_bit_file_keeps_a_small_hot_patch_bright() {
        // 200 × 100 counts of 20000 ± 50 with a 10 × 10 patch at 24000: 0.5 % of the frame,
        // which clipping the hottest 1 % would flatten into the background's top.
        let (w, h) = (200u32, 100u32);
        let mut img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(w, h);
        for (x, y, p) in img.enumerate_pixels_mut() {
            let hot = (50..60).contains(&x) && (40..50).contains(&y);
            p.0[0] = if hot {
                24000
            } else {
                20000 + ((x * 7 + y * 13) % 101) as u16 - 50
            };
        }
        let g = from_dynamic(image::DynamicImage::ImageLuma16(img));
        let patch = g.data[45 * w as usize + 55];
        let background_max = (0..g.data.len())
            .filter(|i| !((50..60).contains(&(i % 200)) && (40..50).contains(&(i / 200))))
            .map(|i| g.data[i])
            .max()
            .unwrap();
        assert_eq!(patch, 255);
        // The background's 100 counts take under 4 % of the 4050-count span: ≤ 10 levels.
        assert!(background_max <= 10, "{background_max}");
    }

    /// SOI, an APP1 segment holding a whole thumbnail (its own SOI … EOI), a scan header and
    /// entropy-coded data with a stuffed `FF 00` and a restart marker, then `tail`.
    fn jpeg(tail: &[u8]) -> Vec<u8> {
        let thumbnail = [0xFF, 0xD8, 0xFF, 0xDA, 0x00, 0x02, 0x12, 0xFF, 0xD9];
        let mut out = vec![0xFF, 0xD8, 0xFF, 0xE1];
        out.extend(((thumbnail.len() + 2) as u16).to_be_bytes());
        out.extend(thumbnail);
        out.extend([0xFF, 0xDA, 0x00, 0x04, 0x01, 0x02]);
        out.extend([0x12, 0xFF, 0x00, 0x34, 0xFF, 0xD3, 0x56]);
        out.extend(tail);
        out
    }

    #[test]
    fn a_jpeg_is_whole_only_with_its_own_end_marker() {
        assert!(jpeg_is_whole(&jpeg(&[0xFF, 0xD9])));
        // Bytes after the end marker (some cameras append data) do not matter.
        assert!(jpeg_is_whole(&jpeg(&[0xFF, 0xD9, 1, 2, 3])));
        // Cut inside the scan: the thumbnail's end marker is not the image's.
        assert!(!jpeg_is_whole(&jpeg(&[])));
        assert!(!jpeg_is_whole(&jpeg(&[0xFF])));
        // A second (progressive) scan, cut.
        assert!(!jpeg_is_whole(&jpeg(&[0xFF, 0xDA, 0x00, 0x03, 0x01, 0x77])));
        assert!(jpeg_is_whole(&jpeg(&[
            0xFF, 0xDA, 0x00, 0x03, 0x01, 0x77, 0xFF, 0xD9
        ])));
        assert!(!jpeg_is_whole(&[0xFF, 0xD8]));
        assert!(!jpeg_is_whole(b"not a jpeg"));
    }
}
