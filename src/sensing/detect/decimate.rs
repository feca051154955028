//! The decimated candidate search's images: the frame decimated (AprilTag 3's `quad_decimate`),
//! and the full-resolution regions searched again where a decimated candidate read nothing.
//!
//! On a large frame most of the candidate stage's work is the clutter's dark components
//! (labelling, tracing, fitting, cutting at pinches), in proportion to their pixels and
//! boundaries: on the image decimated by 2 a quarter of the pixels and half of each boundary.
//! Markers big enough for the decimated image are found there and read, refined and read again
//! at full resolution. A marker too small for it (its cells a pixel or so wide there) still
//! shows as a quad whose corners are too coarse to read it by: the region around every
//! candidate that read nothing is searched again at full resolution, so nothing the full
//! search finds is lost where the decimated one saw a quad.

use crate::model::image::{Gray8, GrayRef};

/// `image` decimated by `factor`: each `factor × factor` block averaged (rounded), the last
/// partial row and column of blocks dropped.
pub fn decimated(image: GrayRef<'_>, factor: usize) -> Gray8 {
    let f = factor.max(1);
    let (w, h) = (image.width as usize, image.height as usize);
    let (sw, sh) = (w / f, h / f);
    let mut data = Vec::with_capacity(sw * sh);
    // Column sums of each block row (whole rows, vectorised), then sums of f columns.
    let mut sums = vec![0u16; sw * f];
    let (area, half) = ((f * f) as u32, (f * f / 2) as u32);
    for by in 0..sh {
        sums.iter_mut().for_each(|s| *s = 0);
        for row in image.data[by * f * w..(by + 1) * f * w].chunks_exact(w) {
            for (s, &v) in sums.iter_mut().zip(&row[..sw * f]) {
                *s += u16::from(v);
            }
        }
        if f == 2 {
            data.extend(
                sums.chunks_exact(2)
                    .map(|c| ((u32::from(c[0]) + u32::from(c[1]) + 2) / 4) as u8),
            );
        } else {
            data.extend(sums.chunks_exact(f).map(|c| {
                let total: u32 = c.iter().map(|&v| u32::from(v)).sum();
                ((total + half) / area) as u8
            }));
        }
    }
    Gray8 {
        width: sw as u32,
        height: sh as u32,
        data,
    }
}

/// The pixels of `image` in the box `[x0, y0, x1, y1]` (inclusive, inside the image).
pub fn cropped(image: GrayRef<'_>, [x0, y0, x1, y1]: [u32; 4]) -> Gray8 {
    let w = image.width as usize;
    let (x0, y0, x1, y1) = (x0 as usize, y0 as usize, x1 as usize, y1 as usize);
    let mut data = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        data.extend_from_slice(&image.data[y * w + x0..=y * w + x1]);
    }
    Gray8 {
        width: (x1 - x0 + 1) as u32,
        height: (y1 - y0 + 1) as u32,
        data,
    }
}

/// The full-resolution regions to search again around the unread candidates' boxes
/// (x0, y0, x1, y1): each box grown by half its extent and two threshold tiles (a marker's
/// quiet zone and the threshold's 3 × 3 tile neighbourhood), its origin put on the tile grid
/// (so that the region's tiles are the frame's, and its threshold the frame's away from its
/// edges), clipped to the image; overlapping regions are merged. Inclusive pixel boxes.
pub fn regions(boxes: &[[f64; 4]], (w, h): (u32, u32), tile_px: usize) -> Vec<[u32; 4]> {
    let tile = tile_px.max(2) as f64;
    let mut out: Vec<[u32; 4]> = Vec::new();
    for &[x0, y0, x1, y1] in boxes {
        if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite()) {
            continue;
        }
        let margin = 0.5 * (x1 - x0).max(y1 - y0) + 2.0 * tile;
        let lo = |v: f64| ((v - margin).max(0.0) / tile).floor() * tile;
        let hi = |v: f64, n: u32| (v + margin).min(f64::from(n) - 1.0).max(0.0);
        let r = [
            lo(x0) as u32,
            lo(y0) as u32,
            hi(x1, w) as u32,
            hi(y1, h) as u32,
        ];
        if r[0] <= r[2] && r[1] <= r[3] {
            out.push(r);
        }
    }
    // Merge overlapping regions until none overlap (the union's box, which keeps its origin
    // on the tile grid).
    let overlaps =
        |a: &[u32; 4], b: &[u32; 4]| a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3];
    let mut merged = true;
    while merged {
        merged = false;
        let mut i = 0;
        while i < out.len() {
            let mut j = i + 1;
            while j < out.len() {
                if overlaps(&out[i], &out[j]) {
                    let b = out.swap_remove(j);
                    let a = &mut out[i];
                    *a = [
                        a[0].min(b[0]),
                        a[1].min(b[1]),
                        a[2].max(b[2]),
                        a[3].max(b[3]),
                    ];
                    merged = true;
                } else {
                    j += 1;
                }
            }
            i += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decimated_image_averages_its_blocks() {
        let image = Gray8 {
            width: 5,
            height: 3,
            data: vec![0, 4, 10, 10, 99, 8, 4, 20, 21, 99, 99, 99, 99, 99, 99],
        };
        let small = decimated(image.view(), 2);
        assert_eq!((small.width, small.height), (2, 1));
        assert_eq!(
            small.data,
            vec![4, 15],
            "(0+4+8+4)/4 and (10+10+20+21)/4 rounded"
        );
    }

    #[test]
    fn regions_are_grown_put_on_the_tile_grid_clipped_and_merged() {
        let r = regions(&[[50.0, 50.0, 60.0, 60.0]], (200, 100), 4);
        // Grown by 5 + 8 px, the origin down to a multiple of 4.
        assert_eq!(r, vec![[36, 36, 73, 73]]);
        let r = regions(
            &[[2.0, 2.0, 10.0, 10.0], [20.0, 5.0, 30.0, 12.0]],
            (40, 30),
            4,
        );
        assert_eq!(r, vec![[0, 0, 39, 25]], "two overlapping regions, clipped");
        assert!(regions(&[[f64::NAN, 0.0, 1.0, 1.0]], (40, 30), 4).is_empty());
    }

    #[test]
    fn a_cropped_image_holds_its_box() {
        let image = Gray8 {
            width: 4,
            height: 3,
            data: (0..12).collect(),
        };
        let c = cropped(image.view(), [1, 1, 2, 2]);
        assert_eq!((c.width, c.height, c.data), (2, 2, vec![5, 6, 9, 10]));
    }
}
