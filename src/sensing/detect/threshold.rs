//! Stage 1: adaptive threshold.
//!
//! AprilTag 3's tile method (Olson, Wang: "AprilTag 2: Efficient and robust fiducial
//! detection", IROS 2016): the image is cut into `tile × tile` tiles; each tile's minimum and
//! maximum, dilated over its 3 × 3 tile neighbourhood, give a local threshold (their mean) and a
//! local contrast. Pixels where the contrast is below `min_contrast` are left unclassified
//! (light), so flat dark or bright areas never produce candidates; strong gradients, dark scenes
//! and glare each get their own local threshold.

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
pub fn threshold(image: crate::model::image::GrayRef<'_>, tile: usize, min_contrast: u8) -> Binary {
    let (w, h) = (image.width as usize, image.height as usize);
    let TileExtrema {
        tile,
        tiles_x: tw,
        min: dmin,
        max: dmax,
        ..
    } = tile_extrema(image, tile);
    // Expand each tile row's thresholds to one value per column, with a mask that is 0 where
    // the contrast is too low (so that no pixel passes), then compare whole rows in u8: a loop
    // the compiler vectorises 16 pixels at a time.
    // Written row by row, never zeroed first.
    let mut data = Vec::with_capacity(w * h);
    let mut limits = vec![0u8; w];
    let mut masks = vec![0u8; w];
    for (y, row) in image.data.chunks_exact(w).enumerate() {
        if y % tile == 0 {
            let ty = y / tile;
            let (lows, highs) = (&dmin[ty * tw..(ty + 1) * tw], &dmax[ty * tw..(ty + 1) * tw]);
            let limit = |(&lo, &hi): (&u8, &u8)| ((u16::from(lo) + u16::from(hi)) / 2) as u8;
            let mask = |(&lo, &hi): (&u8, &u8)| u8::from(hi - lo >= min_contrast);
            expand(&mut limits, tile, lows.iter().zip(highs).map(limit));
            expand(&mut masks, tile, lows.iter().zip(highs).map(mask));
        }
        data.extend(
            row.iter()
                .zip(&limits)
                .zip(&masks)
                .map(|((&v, &limit), &mask)| u8::from(v <= limit) & mask),
        );
    }
    Binary {
        width: w,
        height: h,
        data,
    }
}

/// The tile extrema of `image` with tiles of `tile` (at least 2) pixels.
pub fn tile_extrema(image: crate::model::image::GrayRef<'_>, tile: usize) -> TileExtrema {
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
        let rows = &image.data[ty * tile * w..((ty + 1) * tile).min(h) * w];
        let mut rows = rows.chunks_exact(w);
        if let Some(first) = rows.next() {
            col_min.copy_from_slice(first);
            col_max.copy_from_slice(first);
        }
        for row in rows {
            for ((lo, hi), &v) in col_min.iter_mut().zip(col_max.iter_mut()).zip(row) {
                *lo = (*lo).min(v);
                *hi = (*hi).max(v);
            }
        }
        let (mins, maxs) = (
            &mut tmin[ty * tw..(ty + 1) * tw],
            &mut tmax[ty * tw..(ty + 1) * tw],
        );
        reduce_tiles(&col_min, tile, mins, u8::min);
        reduce_tiles(&col_max, tile, maxs, u8::max);
    }
    // Dilate over the 3 × 3 tile neighbourhood so that edges on tile borders see both sides:
    // separably, along rows then along columns.
    let dilate = |values: &[u8], combine: fn(u8, u8) -> u8| -> Vec<u8> {
        let mut across = values.to_vec();
        for (row, out) in values.chunks_exact(tw).zip(across.chunks_exact_mut(tw)) {
            if tw >= 2 {
                out[0] = combine(row[0], row[1]);
                out[tw - 1] = combine(row[tw - 1], row[tw - 2]);
            }
            for (o, t) in out[1..tw.max(2) - 1].iter_mut().zip(row.windows(3)) {
                *o = combine(combine(t[0], t[1]), t[2]);
            }
        }
        let mut down = across.clone();
        for ty in 0..th {
            let out = &mut down[ty * tw..(ty + 1) * tw];
            if ty > 0 {
                for (o, &v) in out.iter_mut().zip(&across[(ty - 1) * tw..ty * tw]) {
                    *o = combine(*o, v);
                }
            }
            if ty + 1 < th {
                for (o, &v) in out.iter_mut().zip(&across[(ty + 1) * tw..(ty + 2) * tw]) {
                    *o = combine(*o, v);
                }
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

/// Writes each of `values` into `tile` consecutive entries of `out` (the last run may be
/// partial); the common tile of 4 as one 4-byte store per value.
fn expand(out: &mut [u8], tile: usize, values: impl Iterator<Item = u8>) {
    if tile == 4 {
        let mut chunks = out.chunks_exact_mut(4);
        let mut values = values;
        for (chunk, v) in (&mut chunks).zip(&mut values) {
            chunk.copy_from_slice(&[v; 4]);
        }
        if let Some(v) = values.next() {
            for o in chunks.into_remainder() {
                *o = v;
            }
        }
    } else {
        for (chunk, v) in out.chunks_mut(tile).zip(values) {
            for o in chunk {
                *o = v;
            }
        }
    }
}

/// Combines each `tile` consecutive values of `columns` into one of `out` (the last tile may be
/// partial); the common tile of 4 gets a fixed-width loop the compiler unrolls.
fn reduce_tiles(columns: &[u8], tile: usize, out: &mut [u8], combine: fn(u8, u8) -> u8) {
    if tile == 4 {
        let mut chunks = columns.chunks_exact(4);
        for (o, c) in out.iter_mut().zip(&mut chunks) {
            *o = combine(combine(c[0], c[1]), combine(c[2], c[3]));
        }
        if let (Some(o), Some(&first)) =
            (out.get_mut(columns.len() / 4), chunks.remainder().first())
        {
            *o = chunks.remainder().iter().copied().fold(first, combine);
        }
    } else {
        for (o, c) in out.iter_mut().zip(columns.chunks(tile)) {
            *o = c.iter().copied().fold(c[0], combine);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::image::Gray8;

    #[test]
    fn a_dark_square_on_light_is_dark_and_flat_areas_are_not() {
        let mut img = Gray8::filled(40, 40, 200);
        for y in 10..30 {
            for x in 10..30 {
                img.data[y * 40 + x] = 30;
            }
        }
        let b = threshold(img.view(), 4, 20);
        assert_eq!(
            b.data[20 * 40 + 20],
            0,
            "the square's middle is flat: unclassified"
        );
        assert_eq!(b.data[10 * 40 + 12], 1, "its edge is dark");
        assert_eq!(b.data[5 * 40 + 5], 0);
        let flat = threshold(Gray8::filled(16, 16, 10).view(), 4, 20);
        assert!(flat.data.iter().all(|&v| v == 0));
    }
}
