//! Stage 1: adaptive threshold.
//!
//! AprilTag 3's tile method (Olson, Wang: "AprilTag 2: Efficient and robust fiducial
//! detection", IROS 2016): the image is cut into `tile × tile` tiles; each tile's minimum and
//! maximum, dilated over its 3 × 3 tile neighbourhood, give a local threshold (their mean) and a
//! local contrast. Pixels where the contrast is below `min_contrast` are left unclassified
//! (light), so flat dark or bright areas never produce candidates; strong gradients, dark scenes
//! and glare each get their own local threshold.

use crate::image::Gray8;

/// A binary image: 1 = dark (ink), 0 = light or unclassified.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Binary {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// `width × height` values 0 or 1.
    pub data: Vec<u8>,
}

/// Thresholds `image` with tiles of `tile` pixels and a minimum local contrast.
pub fn threshold(image: &Gray8, tile: usize, min_contrast: u8) -> Binary {
    let (w, h) = (image.width as usize, image.height as usize);
    let tile = tile.max(2);
    let (tw, th) = (w.div_ceil(tile), h.div_ceil(tile));
    let mut tmin = vec![255u8; tw * th];
    let mut tmax = vec![0u8; tw * th];
    for y in 0..h {
        let row = &image.data[y * w..(y + 1) * w];
        let ty = y / tile;
        for (tx, chunk) in row.chunks(tile).enumerate() {
            let (mut lo, mut hi) = (255u8, 0u8);
            for &v in chunk {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            let i = ty * tw + tx;
            tmin[i] = tmin[i].min(lo);
            tmax[i] = tmax[i].max(hi);
        }
    }
    // Dilate over the 3 × 3 tile neighbourhood so that edges on tile borders see both sides.
    let mut dmin = vec![255u8; tw * th];
    let mut dmax = vec![0u8; tw * th];
    for ty in 0..th {
        for tx in 0..tw {
            let (mut lo, mut hi) = (255u8, 0u8);
            for ny in ty.saturating_sub(1)..(ty + 2).min(th) {
                for nx in tx.saturating_sub(1)..(tx + 2).min(tw) {
                    lo = lo.min(tmin[ny * tw + nx]);
                    hi = hi.max(tmax[ny * tw + nx]);
                }
            }
            dmin[ty * tw + tx] = lo;
            dmax[ty * tw + tx] = hi;
        }
    }
    let mut data = vec![0u8; w * h];
    for y in 0..h {
        let ty = y / tile;
        let row = &image.data[y * w..(y + 1) * w];
        let out = &mut data[y * w..(y + 1) * w];
        for (tx, (chunk, o)) in row.chunks(tile).zip(out.chunks_mut(tile)).enumerate() {
            let i = ty * tw + tx;
            let (lo, hi) = (dmin[i], dmax[i]);
            if hi - lo < min_contrast {
                continue;
            }
            let t = ((u16::from(lo) + u16::from(hi)) / 2) as u8;
            for (v, b) in chunk.iter().zip(o.iter_mut()) {
                *b = u8::from(*v <= t);
            }
        }
    }
    Binary {
        width: w,
        height: h,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dark_square_on_light_is_dark_and_flat_areas_are_not() {
        let mut img = Gray8::filled(40, 40, 200);
        for y in 10..30 {
            for x in 10..30 {
                img.data[y * 40 + x] = 30;
            }
        }
        let b = threshold(&img, 4, 20);
        assert_eq!(
            b.data[20 * 40 + 20],
            0,
            "the square's middle is flat: unclassified"
        );
        assert_eq!(b.data[10 * 40 + 12], 1, "its edge is dark");
        assert_eq!(b.data[5 * 40 + 5], 0);
        let flat = threshold(&Gray8::filled(16, 16, 10), 4, 20);
        assert!(flat.data.iter().all(|&v| v == 0));
    }
}
