//! Thermal palettes: the one table that maps a display level (0 = coldest, 255 = hottest) to a
//! colour, used by the thermal renderer to colour its 8-bit output and by the detector's input
//! to map a palette-coloured image back to a hot-is-bright scalar (nearest colour in the table).
//!
//! - `white-hot`: gray, hot bright; `black-hot`: gray, hot dark (exactly 255 − white-hot).
//! - `jet`: MATLAB's and OpenCV's `COLORMAP_JET` (dark blue → blue → cyan → yellow → red →
//!   dark red), each channel the clamped tent 1.5 − |4x − c| with c = 3, 2, 1 for red, green,
//!   blue at x = level / 255; OpenCV's own table agrees within a few levels per channel (the
//!   interop test measures it).
//! - `ironbow`: black → indigo → magenta → red → orange → yellow → white, piecewise linear
//!   through seven colours of our own choosing that resemble FLIR's Ironbow [est.]: FLIR does
//!   not publish its table, so a FLIR ironbow image maps back approximately (monotonically), an
//!   image written with this table exactly.
//!
//! Every palette's 256 colours are distinct, so mapping a table colour back gives its level
//! exactly; a colour not in the table (JPEG artefacts, another vendor's ironbow) gets the level
//! of the nearest table colour (Euclidean distance in RGB, the lower level on ties).

/// A palette name that is not one of [`Palette::NAMES`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("palette: '{name}' is not a palette; allowed: {}", Palette::NAMES.join(", "))]
pub struct UnknownPalette {
    /// The name as given.
    pub name: String,
}

use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::OnceLock;

/// A thermal palette (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Palette {
    /// Gray, hot is bright (default).
    #[default]
    WhiteHot,
    /// Gray, hot is dark.
    BlackHot,
    /// FLIR-like ironbow: black, indigo, magenta, red, orange, yellow, white [est.].
    Ironbow,
    /// MATLAB / OpenCV jet: dark blue (cold) to dark red (hot).
    Jet,
}

/// Ironbow's control points: (level, colour), piecewise linear between them.
const IRONBOW: [(f64, [f64; 3]); 7] = [
    (0.0, [0.0, 0.0, 0.0]),
    (40.0, [30.0, 0.0, 120.0]),
    (90.0, [140.0, 0.0, 160.0]),
    (140.0, [220.0, 50.0, 60.0]),
    (190.0, [250.0, 140.0, 0.0]),
    (230.0, [255.0, 215.0, 50.0]),
    (255.0, [255.0, 255.0, 255.0]),
];

impl Palette {
    /// Every palette, in the order of [`Palette::NAMES`].
    pub const ALL: [Palette; 4] = [
        Palette::WhiteHot,
        Palette::BlackHot,
        Palette::Ironbow,
        Palette::Jet,
    ];
    /// The names `--palette` and scene files accept.
    pub const NAMES: [&'static str; 4] = ["white-hot", "black-hot", "ironbow", "jet"];

    /// The palette's name (as `--palette` takes it).
    pub fn name(self) -> &'static str {
        let i = Palette::ALL.iter().position(|p| *p == self).unwrap_or(0);
        Palette::NAMES[i]
    }

    /// The palette called `name`, or a one-line error naming the allowed ones.
    pub fn parse(name: &str) -> Result<Palette, UnknownPalette> {
        Palette::NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Palette::ALL[i])
            .ok_or_else(|| UnknownPalette {
                name: name.to_string(),
            })
    }

    /// Whether the palette is gray (written as 8-bit gray rather than RGB).
    pub fn is_gray(self) -> bool {
        matches!(self, Palette::WhiteHot | Palette::BlackHot)
    }

    /// The palette's table: the colour of each display level (0 = coldest, 255 = hottest).
    pub fn table(self) -> &'static [[u8; 3]; 256] {
        static TABLES: OnceLock<[[[u8; 3]; 256]; 4]> = OnceLock::new();
        let tables = TABLES.get_or_init(|| Palette::ALL.map(build_table));
        let i = Palette::ALL.iter().position(|p| *p == self).unwrap_or(0);
        &tables[i]
    }

    /// The colour of display level `level` (0 = coldest, 255 = hottest).
    #[inline]
    pub fn colour(self, level: u8) -> [u8; 3] {
        self.table()[level as usize]
    }

    /// The display level (0 = coldest, 255 = hottest) of the table colour nearest `rgb`.
    pub fn level(self, rgb: [u8; 3]) -> u8 {
        let mut best = (u32::MAX, 0u8);
        for (level, c) in self.table().iter().enumerate() {
            let d: u32 = (0..3)
                .map(|k| {
                    let e = i32::from(c[k]) - i32::from(rgb[k]);
                    (e * e) as u32
                })
                .sum();
            if d < best.0 {
                best = (d, level as u8);
            }
        }
        best.1
    }

    /// Maps interleaved RGB samples (3 per pixel) to hot-is-bright levels, one per pixel
    /// (each distinct colour is looked up once).
    pub fn levels(self, rgb: &[u8]) -> Vec<u8> {
        let mut cache: HashMap<[u8; 3], u8> = HashMap::new();
        rgb.chunks_exact(3)
            .map(|p| {
                let key = [p[0], p[1], p[2]];
                *cache.entry(key).or_insert_with(|| self.level(key))
            })
            .collect()
    }
}

impl std::str::FromStr for Palette {
    type Err = UnknownPalette;
    fn from_str(s: &str) -> Result<Palette, UnknownPalette> {
        Palette::parse(s)
    }
}

fn build_table(palette: Palette) -> [[u8; 3]; 256] {
    let mut table = [[0u8; 3]; 256];
    for (level, entry) in table.iter_mut().enumerate() {
        let l = level as f64;
        let rgb: [f64; 3] = match palette {
            Palette::WhiteHot => [l; 3],
            Palette::BlackHot => [255.0 - l; 3],
            Palette::Jet => {
                let x = l / 255.0;
                let tent = |c: f64| (1.5 - (4.0 * x - c).abs()).clamp(0.0, 1.0) * 255.0;
                [tent(3.0), tent(2.0), tent(1.0)]
            }
            Palette::Ironbow => {
                let k = IRONBOW
                    .windows(2)
                    .position(|w| l <= w[1].0)
                    .unwrap_or(IRONBOW.len() - 2);
                let ((l0, c0), (l1, c1)) = (IRONBOW[k], IRONBOW[k + 1]);
                let t = (l - l0) / (l1 - l0);
                [0, 1, 2].map(|i| c0[i] + t * (c1[i] - c0[i]))
            }
        };
        *entry = rgb.map(|v| v.round().clamp(0.0, 255.0) as u8);
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_table_colour_maps_back_to_its_level() {
        for p in Palette::ALL {
            for level in 0..=255u8 {
                assert_eq!(p.level(p.colour(level)), level, "{} {level}", p.name());
            }
        }
    }

    #[test]
    fn gray_palettes_are_exact_and_black_hot_inverts() {
        for level in 0..=255u8 {
            assert_eq!(Palette::WhiteHot.colour(level), [level; 3]);
            assert_eq!(Palette::BlackHot.colour(level), [255 - level; 3]);
        }
        // A dark pixel in a black-hot image is hot.
        assert_eq!(
            Palette::BlackHot.levels(&[10, 10, 10, 250, 250, 250]),
            [245, 5]
        );
    }

    #[test]
    fn jet_runs_from_dark_blue_to_dark_red_and_ironbow_from_black_to_white() {
        assert_eq!(Palette::Jet.colour(0), [0, 0, 128]);
        assert_eq!(Palette::Jet.colour(255), [128, 0, 0]);
        assert_eq!(Palette::Ironbow.colour(0), [0, 0, 0]);
        assert_eq!(Palette::Ironbow.colour(255), [255, 255, 255]);
        // A colour off the table (a JPEG-shifted orange) goes to the nearest level.
        let orange = Palette::Ironbow.colour(190);
        let shifted = [orange[0] - 3, orange[1] + 2, orange[2] + 4];
        assert!(Palette::Ironbow.level(shifted).abs_diff(190) <= 3);
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for p in Palette::ALL {
            assert_eq!(Palette::parse(p.name()).unwrap(), p);
        }
        let e = Palette::parse("hot-pink").unwrap_err().to_string();
        assert_eq!(
            e,
            "palette: 'hot-pink' is not a palette; allowed: white-hot, black-hot, ironbow, jet"
        );
    }
}
