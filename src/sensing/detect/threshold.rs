//! Stage 1: adaptive threshold.
//!
//! AprilTag 3's tile method (Olson, Wang: "AprilTag 2: Efficient and robust fiducial
//! detection", IROS 2016): the image is cut into `tile × tile` tiles; each tile's minimum and
//! maximum, dilated over its 3 × 3 tile neighbourhood, give a local threshold (their mean) and a
//! local contrast. Pixels where the contrast is below `min_contrast` are left unclassified
//! (light), so flat dark or bright areas never produce candidates; strong gradients, dark scenes
//! and glare each get their own local threshold.

use crate::model::image::Gray8;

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

/// Per-tile extrema of an image, each dilated over its 3 × 3 tile neighbourhood.
#[derive(Debug, Clone)]
pub struct TileExtrema {
    /// Tile side (px).
    pub tile: usize,
    /// Tiles across.
    pub tiles_x: usize,
    /// Tiles down.
    pub tiles_y: usize,
    /// Dilated minimum per tile, row-major.
    pub min: Vec<u8>,
    /// Dilated maximum per tile, row-major.
    pub max: Vec<u8>,
}

/// Thresholds `image` with tiles of `tile` pixels and a minimum local contrast.
pub fn threshold(image: &Gray8, tile: usize, min_contrast: u8) -> Binary {
    let (w, h) = (image.width as usize, image.height as usize);
    let TileExtrema {
        tile,
        tiles_x: tw,
        min: dmin,
        max: dmax,
        ..
    } = tile_extrema(image, tile);
    // Expand each tile row's thresholds to one value per column (−1 where the contrast is too
    // low, so that no pixel passes), then compare whole rows: a loop the compiler vectorises.
    let mut data = vec![0u8; w * h];
    let mut limits = vec![-1i16; w];
    for y in 0..h {
        let ty = y / tile;
        if y % tile == 0 {
            for (x, limit) in limits.iter_mut().enumerate() {
                let i = ty * tw + x / tile;
                let (lo, hi) = (dmin[i], dmax[i]);
                *limit = if hi - lo < min_contrast {
                    -1
                } else {
                    ((u16::from(lo) + u16::from(hi)) / 2) as i16
                };
            }
        }
        let row = &image.data[y * w..(y + 1) * w];
        let out = &mut data[y * w..(y + 1) * w];
        for ((v, b), &limit) in row.iter().zip(out.iter_mut()).zip(&limits) {
            *b = u8::from(i16::from(*v) <= limit);
        }
    }
    Binary {
        width: w,
        height: h,
        data,
    }
}

/// The tile extrema of `image` with tiles of `tile` (at least 2) pixels.
pub fn tile_extrema(image: &Gray8, tile: usize) -> TileExtrema {
    let (w, h) = (image.width as usize, image.height as usize);
    let tile = tile.max(2);
    let (tw, th) = (w.div_ceil(tile), h.div_ceil(tile));
    let mut tmin = vec![255u8; tw * th];
    let mut tmax = vec![0u8; tw * th];
    // Per tile row: element-wise min/max down the tile's rows (whole rows, vectorised), then
    // one reduction per tile.
    let mut col_min = vec![255u8; w];
    let mut col_max = vec![0u8; w];
    for ty in 0..th {
        col_min.fill(255);
        col_max.fill(0);
        for y in ty * tile..((ty + 1) * tile).min(h) {
            let row = &image.data[y * w..(y + 1) * w];
            for ((lo, hi), &v) in col_min.iter_mut().zip(col_max.iter_mut()).zip(row) {
                *lo = (*lo).min(v);
                *hi = (*hi).max(v);
            }
        }
        let (mins, maxs) = (
            &mut tmin[ty * tw..(ty + 1) * tw],
            &mut tmax[ty * tw..(ty + 1) * tw],
        );
        for (tx, (lo, hi)) in col_min.chunks(tile).zip(col_max.chunks(tile)).enumerate() {
            mins[tx] = lo.iter().copied().fold(255u8, u8::min);
            maxs[tx] = hi.iter().copied().fold(0u8, u8::max);
        }
    }
    // Dilate over the 3 × 3 tile neighbourhood so that edges on tile borders see both sides:
    // separably, along rows then along columns.
    let dilate = |values: &[u8], combine: fn(u8, u8) -> u8| -> Vec<u8> {
        let mut across = values.to_vec();
        for ty in 0..th {
            let row = &values[ty * tw..(ty + 1) * tw];
            let out = &mut across[ty * tw..(ty + 1) * tw];
            for tx in 0..tw {
                let mut v = row[tx];
                if tx > 0 {
                    v = combine(v, row[tx - 1]);
                }
                if tx + 1 < tw {
                    v = combine(v, row[tx + 1]);
                }
                out[tx] = v;
            }
        }
        let mut down = across.clone();
        for ty in 0..th {
            for tx in 0..tw {
                let mut v = across[ty * tw + tx];
                if ty > 0 {
                    v = combine(v, across[(ty - 1) * tw + tx]);
                }
                if ty + 1 < th {
                    v = combine(v, across[(ty + 1) * tw + tx]);
                }
                down[ty * tw + tx] = v;
            }
        }
        down
    };
    TileExtrema {
        tile,
        tiles_x: tw,
        tiles_y: th,
        min: dilate(&tmin, u8::min),
        max: dilate(&tmax, u8::max),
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
