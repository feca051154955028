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
        .map_err(|e| decode(e.to_string()))?;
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
    reader.decode().map_err(|e| decode(e.to_string()))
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
}
