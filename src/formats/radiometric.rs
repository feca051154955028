//! Radiometric thermal images: 16-bit counts linear in scene temperature, T \[K\] =
//! counts × `kelvin_per_count` + `offset_k`, and their stretch to 8 bits for the detector.
//!
//! **Presets** (`--radiometric NAME`):
//! - `artuga`: this crate's renderer, 0.01 K per count, offset 0
//!   ([`crate::model::heat::COUNTS_PER_KELVIN`] = 100 counts per kelvin).
//! - `flir-tlinear-0.01`: FLIR Boson / Tau TLinear, high resolution: T = counts × 0.01 K
//!   [est.: FLIR's Boson radiometry documents are not public; this is the scale FLIR's SDK
//!   samples and users report].
//! - `flir-tlinear-0.1`: the same, low resolution: T = counts × 0.1 K [est., as above].
//! - `flir-tlinear-0.04`, `flir-tlinear-0.4`: FLIR Ax5-series TemperatureLinear, high and low
//!   resolution: T = counts × 0.04 K or × 0.4 K [checked: FLIR support note "What is the
//!   relation between TemperatureLinearResolution and SensorGainMode … for the FLIR Ax5
//!   series?"].
//! - `linear:K_PER_COUNT:OFFSET_K`, any other camera: e.g. `linear:0.01:0`.
//!
//! **Stretch.** The detector reads 8-bit images; a marker a few hundred counts deep in a 65 535
//! range must keep its contrast. [`stretch_u16`] maps the range from the k-th coldest to the
//! k-th hottest sample linearly to 0..=255 (k = [`STRETCH_TAIL`] of the pixels, at least 1):
//! a dead or hot pixel, or a few, do not set the range, and any object larger than k pixels
//! keeps its full contrast. (Percentile stretches of 1 %/99 % lose a marker that covers less
//! than 1 % of the frame: see `tests/thermal.rs`.)

use crate::model::image::Gray8;

/// A radiometric scale that could not be read: what was given, what is wrong, what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("radiometric: '{text}' {why}; {allowed}")]
pub struct ScaleError {
    /// The scale as given.
    pub text: String,
    /// What is wrong with it.
    pub why: &'static str,
    /// The presets and the linear form.
    pub allowed: String,
}

/// A linear radiometric scale: T \[K\] = counts × `kelvin_per_count` + `offset_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiometricScale {
    /// Kelvin per count (positive).
    pub kelvin_per_count: f64,
    /// Temperature (K) of count 0.
    pub offset_k: f64,
}

/// The named presets: (name, kelvin per count, offset K).
pub const PRESETS: [(&str, f64, f64); 5] = [
    ("artuga", 1.0 / crate::model::heat::COUNTS_PER_KELVIN, 0.0),
    ("flir-tlinear-0.01", 0.01, 0.0),
    ("flir-tlinear-0.1", 0.1, 0.0),
    ("flir-tlinear-0.04", 0.04, 0.0),
    ("flir-tlinear-0.4", 0.4, 0.0),
];

/// Share of the pixels at each end left out of the 16-to-8-bit stretch (0.02 %: 66 pixels of
/// a 640 × 512 frame).
pub const STRETCH_TAIL: f64 = 0.0002;

impl RadiometricScale {
    /// Parses a preset name or `linear:K_PER_COUNT:OFFSET_K` (see the module doc).
    pub fn parse(text: &str) -> Result<RadiometricScale, ScaleError> {
        let names: Vec<&str> = PRESETS.iter().map(|p| p.0).collect();
        let allowed = format!(
            "allowed: {}, or linear:K_PER_COUNT:OFFSET_K (e.g. linear:0.01:0)",
            names.join(", ")
        );
        if let Some(&(_, k, o)) = PRESETS.iter().find(|p| p.0 == text) {
            return Ok(RadiometricScale {
                kelvin_per_count: k,
                offset_k: o,
            });
        }
        let bad = |why: &'static str| ScaleError {
            text: text.to_string(),
            why,
            allowed: allowed.clone(),
        };
        let Some(rest) = text.strip_prefix("linear:") else {
            return Err(bad("is not a scale"));
        };
        let parts: Vec<&str> = rest.split(':').collect();
        if parts.len() != 2 {
            return Err(bad("needs two numbers after linear:"));
        }
        let number = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        let (Some(k), Some(o)) = (number(parts[0]), number(parts[1])) else {
            return Err(bad("has a number that does not parse"));
        };
        if !(k > 0.0 && k <= 10.0) {
            return Err(bad("needs 0 < K_PER_COUNT <= 10"));
        }
        if !(-1000.0..=1000.0).contains(&o) {
            return Err(bad("needs -1000 <= OFFSET_K <= 1000"));
        }
        Ok(RadiometricScale {
            kelvin_per_count: k,
            offset_k: o,
        })
    }

    /// The temperature (K) of `counts`.
    #[inline]
    pub fn kelvin(&self, counts: f64) -> f64 {
        counts * self.kelvin_per_count + self.offset_k
    }

    /// The temperature (°C) of `counts`.
    #[inline]
    pub fn celsius(&self, counts: f64) -> f64 {
        self.kelvin(counts) - 273.15
    }
}

/// The (low, high) sample values of the stretch: the k-th smallest and k-th largest sample,
/// k = max(1, [`STRETCH_TAIL`] × n).
pub fn stretch_range(samples: &[u16]) -> (u16, u16) {
    let mut histogram = vec![0u32; 65536];
    for &s in samples {
        histogram[s as usize] += 1;
    }
    let k = ((samples.len() as f64 * STRETCH_TAIL) as u64).max(1);
    let find = |iter: &mut dyn Iterator<Item = (usize, &u32)>| {
        let mut seen = 0u64;
        for (v, &c) in iter {
            seen += u64::from(c);
            if seen >= k {
                return v as u16;
            }
        }
        0
    };
    let lo = find(&mut histogram.iter().enumerate());
    let hi = find(&mut histogram.iter().enumerate().rev());
    (lo, hi.max(lo))
}

/// Maps 16-bit samples to 8 bits linearly over [`stretch_range`] (at least `min_span` counts
/// wide, so a flat frame is not stretched into noise), optionally inverted.
pub fn stretch_u16(width: u32, height: u32, samples: &[u16], min_span: f64, invert: bool) -> Gray8 {
    let (lo, hi) = stretch_range(samples);
    let lo = f64::from(lo);
    let span = (f64::from(hi) - lo).max(min_span.max(1.0));
    let data = samples
        .iter()
        .map(|&s| {
            let v = ((f64::from(s) - lo) / span * 255.0)
                .round()
                .clamp(0.0, 255.0) as u8;
            if invert { 255 - v } else { v }
        })
        .collect();
    Gray8 {
        width,
        height,
        data,
    }
}

/// Smallest temperature span (K) [`detector_view`] stretches to 0..=255: a flat frame's noise
/// is not blown up into contrast.
pub const MIN_STRETCH_K: f64 = 1.0;

/// The detector's 8-bit view of a radiometric frame: hot bright, [`stretch_u16`] over at least
/// [`MIN_STRETCH_K`].
pub fn detector_view(counts: &crate::model::image::Gray16, scale: &RadiometricScale) -> Gray8 {
    stretch_u16(
        counts.width,
        counts.height,
        &counts.data,
        MIN_STRETCH_K / scale.kelvin_per_count,
        false,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_and_linear_scales_parse() {
        let s = RadiometricScale::parse("flir-tlinear-0.01").unwrap();
        assert!((s.celsius(30815.0) - 35.0).abs() < 1e-9);
        let s = RadiometricScale::parse("artuga").unwrap();
        assert_eq!(s.kelvin_per_count, 0.01);
        let s = RadiometricScale::parse("linear:0.04:-10").unwrap();
        assert!((s.kelvin(1000.0) - 30.0).abs() < 1e-9);
    }

    #[test]
    fn malformed_scales_are_refused_with_one_line() {
        for bad in [
            "",
            "linear",
            "linear:0.01",
            "linear:x:0",
            "linear:0:0",
            "linear:-0.01:0",
            "linear:0.01:nan",
            "linear:0.01:0:3",
            "flir",
        ] {
            let e = RadiometricScale::parse(bad).unwrap_err().to_string();
            assert!(e.starts_with("radiometric: '"), "{e}");
            assert!(e.contains("allowed: artuga, flir-tlinear-0.01"), "{e}");
            assert!(!e.contains('\n'));
        }
    }

    #[test]
    fn the_stretch_ignores_a_few_outliers_but_keeps_a_small_object() {
        // A 640 × 512 frame at 29315 counts with a 30 × 30 object at 29315..=36315 (a marker at
        // ~5 m: 0.27 % of the frame) and 10 pixels of sun at 65535.
        let (w, h) = (640u32, 512u32);
        let mut s = vec![29315u16; (w * h) as usize];
        for y in 0..30 {
            for x in 0..30 {
                s[(100 + y) * 640 + 100 + x] = if (x / 5 + y / 5) % 2 == 0 {
                    36315
                } else {
                    31815
                };
            }
        }
        for p in s.iter_mut().take(10) {
            *p = 65535;
        }
        assert_eq!(stretch_range(&s), (29315, 36315));
        let g = stretch_u16(w, h, &s, 1.0, false);
        assert_eq!(g.data[100 * 640 + 100], 255);
        assert_eq!(
            g.data[100 * 640 + 105],
            91,
            "cork: (31815 − 29315) / 7000 × 255"
        );
        assert_eq!(g.data[20 * 640], 0);
        assert_eq!(stretch_u16(w, h, &s, 1.0, true).data[20 * 640], 255);
    }
}
