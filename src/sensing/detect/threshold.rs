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
    threshold_by(image, &tile_extrema(image, tile), min_contrast)
}

/// [`threshold`] by tile extrema already computed for `image` (a search that thresholds the
/// same image both ways computes them once).
pub fn threshold_by(
    image: crate::model::image::GrayRef<'_>,
    extrema: &TileExtrema,
    min_contrast: u8,
) -> Binary {
    let (w, h) = (image.width as usize, image.height as usize);
    let tile = extrema.tile;
    // Expand each tile row's thresholds to one value per column, with a mask that is 0 where
    // the contrast is too low (so that no pixel passes), then compare whole rows in u8: a loop
    // the compiler vectorises 16 pixels at a time.
    // Written row by row, never zeroed first.
    let mut data = Vec::with_capacity(w * h);
    let mut limits = vec![0u8; w];
    let mut masks = vec![0u8; w];
    for (y, row) in image.data.chunks_exact(w).enumerate() {
        if y % tile == 0 {
            let (lows, highs) = extrema.row(y / tile);
            let limit = |(&lo, &hi): (&u8, &u8)| ((u16::from(lo) + u16::from(hi)) / 2) as u8;
            expand(&mut limits, tile, lows.iter().zip(highs).map(limit));
            extrema.expand_mask(&mut masks, y / tile, min_contrast);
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

/// Thresholds `image` against its local mean, as OpenCV's ArUco does: a pixel is dark when it
/// lies more than `offset` below the mean of the `window × window` square around it (clipped
/// at the image's edges) and its tiles (`tile` px, as [`threshold`]'s) span at least
/// `min_contrast`. Noisier than [`threshold`] on flat areas, but a pixel that lies between a
/// darker and a lighter neighbour (a grey border between cold ground and a hot ring) is
/// judged against what is around it, not against the extremes of its tiles.
///
/// Separable box sums, whole-row loops that vectorise: a running sum of each column over the
/// window's rows (u16: at most 255 · 255 rows), then per row a prefix sum and the difference
/// of its ends; a pixel is dark when (v + offset) · count < sum, with count the clipped
/// window's pixels.
pub fn threshold_local_mean(
    image: crate::model::image::GrayRef<'_>,
    window: usize,
    offset: u8,
    tile: usize,
    min_contrast: u8,
) -> Binary {
    threshold_local_mean_by(
        image,
        &tile_extrema(image, tile),
        window,
        offset,
        min_contrast,
    )
}

/// [`threshold_local_mean`] by tile extrema already computed for `image`.
pub fn threshold_local_mean_by(
    image: crate::model::image::GrayRef<'_>,
    extrema: &TileExtrema,
    window: usize,
    offset: u8,
    min_contrast: u8,
) -> Binary {
    let (w, h) = (image.width as usize, image.height as usize);
    // As in [`threshold`], pixels whose tiles show too little contrast stay unclassified: flat
    // noisy areas give no components.
    let tile = extrema.tile;
    // The window's half side; at most 127 so that a column's sum fits u16.
    let r = (window.max(1) / 2).min(127);
    let row = |y: usize| &image.data[y * w..(y + 1) * w];
    // Column sums over rows [y - r, y + r] clipped, updated row by row.
    let mut columns = vec![0u16; w];
    for y in 0..(r + 1).min(h) {
        for (c, &v) in columns.iter_mut().zip(row(y)) {
            *c += u16::from(v);
        }
    }
    // The clipped window's width at each column.
    let widths: Vec<u32> = (0..w)
        .map(|x| ((x + r + 1).min(w) - x.saturating_sub(r)) as u32)
        .collect();
    let mut prefix = vec![0u32; w + 1];
    let mut sums = vec![0u32; w];
    let mut masks = vec![0u8; w];
    let mut data = Vec::with_capacity(w * h);
    for y in 0..h {
        if y > 0 {
            if y + r < h {
                for (c, &v) in columns.iter_mut().zip(row(y + r)) {
                    *c += u16::from(v);
                }
            }
            if y > r {
                for (c, &v) in columns.iter_mut().zip(row(y - r - 1)) {
                    *c -= u16::from(v);
                }
            }
        }
        let mut acc = 0u32;
        for (p, &c) in prefix[1..].iter_mut().zip(&columns) {
            acc += u32::from(c);
            *p = acc;
        }
        // Window sums: the prefix at the window's right end minus at its left; the middle
        // columns as one slice difference.
        for (x, s) in sums.iter_mut().enumerate().take(r.min(w)) {
            *s = prefix[(x + r + 1).min(w)] - prefix[0];
        }
        if w > 2 * r {
            for ((s, &hi), &lo) in sums[r..w - r]
                .iter_mut()
                .zip(&prefix[2 * r + 1..])
                .zip(&prefix[..w - 2 * r])
            {
                *s = hi - lo;
            }
        }
        for (x, s) in sums.iter_mut().enumerate().skip(r.max(w.saturating_sub(r))) {
            *s = prefix[w] - prefix[x - r];
        }
        if y % tile == 0 {
            extrema.expand_mask(&mut masks, y / tile, min_contrast);
        }
        let rows = ((y + r + 1).min(h) - y.saturating_sub(r)) as u32;
        let offset = u32::from(offset);
        data.extend(row(y).iter().zip(&sums).zip(&widths).zip(&masks).map(
            |(((&v, &sum), &width), &mask)| {
                u8::from((u32::from(v) + offset) * rows * width < sum) & mask
            },
        ));
    }
    Binary {
        width: w,
        height: h,
        data,
    }
}

impl TileExtrema {
    /// The dilated minima and maxima of tile row `ty`.
    fn row(&self, ty: usize) -> (&[u8], &[u8]) {
        let span = ty * self.tiles_x..(ty + 1) * self.tiles_x;
        (&self.min[span.clone()], &self.max[span])
    }

    /// Writes into `masks` (one value per pixel column) 1 where tile row `ty`'s dilated
    /// extrema span at least `min_contrast`, else 0.
    fn expand_mask(&self, masks: &mut [u8], ty: usize, min_contrast: u8) {
        let (lows, highs) = self.row(ty);
        let mask = |(&lo, &hi): (&u8, &u8)| u8::from(hi - lo >= min_contrast);
        expand(masks, self.tile, lows.iter().zip(highs).map(mask));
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
    let mut scratch = Vec::with_capacity(w);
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
        reduce_tiles(&col_min, tile, mins, u8::min, &mut scratch);
        reduce_tiles(&col_max, tile, maxs, u8::max, &mut scratch);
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

/// Reduces each run of `tile` consecutive `columns` into one entry of `out` with `combine`
/// (the last run may be partial). The common tile of 4 in three whole-row passes that
/// vectorise: each entry combined with its right neighbour (`scratch`), those pairs with the
/// pairs two along (every window of four), then every fourth window picked.
fn reduce_tiles(
    columns: &[u8],
    tile: usize,
    out: &mut [u8],
    combine: impl Fn(u8, u8) -> u8 + Copy,
    scratch: &mut Vec<u8>,
) {
    let n = columns.len();
    if tile == 4 && n >= 4 {
        // Pairs of neighbours, then pairs of pairs two apart (each a whole-row pass the
        // compiler vectorises), so that entry 4t holds the min or max of columns 4t..4t + 4.
        scratch.clear();
        scratch.extend(
            columns[..n - 1]
                .iter()
                .zip(&columns[1..])
                .map(|(&a, &b)| combine(a, b)),
        );
        let pairs = scratch.len();
        scratch.resize(2 * pairs - 2, 0);
        let (pairs_of, fours) = scratch.split_at_mut(pairs);
        for (f, (&p, &q)) in fours.iter_mut().zip(pairs_of.iter().zip(&pairs_of[2..])) {
            *f = combine(p, q);
        }
        let whole = n / 4;
        for (o, &f) in out.iter_mut().zip(fours.iter().step_by(4)).take(whole) {
            *o = f;
        }
        if let (Some(o), Some(&first)) = (out.get_mut(whole), columns.get(4 * whole)) {
            *o = columns[4 * whole..].iter().copied().fold(first, combine);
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

    #[test]
    fn the_local_mean_is_the_clipped_windows_mean() {
        // Against a direct sum over each pixel's clipped window, on seeded noise with a
        // gradient, for windows narrower and wider than the image.
        let mut state = 12345u32;
        for (w, h) in [(37usize, 23usize), (5, 9), (64, 4)] {
            let data: Vec<u8> = (0..w * h)
                .map(|i| {
                    state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    ((state >> 24) as usize / 2 + (i % w) * 3) as u8
                })
                .collect();
            let img = Gray8 {
                width: w as u32,
                height: h as u32,
                data,
            };
            for window in [1, 3, 13, 41] {
                let got = threshold_local_mean(img.view(), window, 7, 4, 0);
                let r = window / 2;
                for y in 0..h {
                    for x in 0..w {
                        let (y0, y1) = (y.saturating_sub(r), (y + r + 1).min(h));
                        let (x0, x1) = (x.saturating_sub(r), (x + r + 1).min(w));
                        let mut total = 0u64;
                        for yy in y0..y1 {
                            for xx in x0..x1 {
                                total += u64::from(img.data[yy * w + xx]);
                            }
                        }
                        let count = ((y1 - y0) * (x1 - x0)) as u64;
                        let dark = (u64::from(img.data[y * w + x]) + 7) * count < total;
                        assert_eq!(
                            got.data[y * w + x],
                            u8::from(dark),
                            "{w}x{h} {window} ({x}, {y})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_local_mean_keeps_a_grey_ring_between_dark_and_light_dark() {
        // Dark ground (60), a 3 px light band (240) and inside it a 3 px grey ring (170) around
        // a light middle: the tile threshold's mean of the extremes (150) calls the grey light;
        // the local mean (196 over 13 × 13) keeps it darker than what is around it.
        let mut img = Gray8::filled(60, 60, 60);
        for y in 10..50 {
            for x in 10..50 {
                let edge = (x - 10).min(49 - x).min(y - 10).min(49 - y);
                img.data[y * 60 + x] = match edge {
                    0..=2 => 240,
                    3..=5 => 170,
                    _ => 240,
                };
            }
        }
        let grey = 14 * 60 + 30; // inside the grey ring, on its middle row
        assert_eq!(threshold(img.view(), 4, 20).data[grey], 0);
        let local = threshold_local_mean(img.view(), 13, 7, 4, 20);
        assert_eq!(local.data[grey], 1);
        assert_eq!(local.data[30 * 60 + 30], 0, "the light middle");
        assert_eq!(local.data[2 * 60 + 2], 0, "flat ground is not dark");
    }
}
