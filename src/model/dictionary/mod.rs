//! Marker dictionaries: codes, rotations, minimum distance, lookup with error correction.
//!
//! A dictionary is a list of square binary codes of `bits × bits` cells. **Bit convention**
//! (OpenCV's): cells are numbered row-major from the top-left cell of the marker as printed,
//! top row first, and 1 = white, 0 = black. A [`Code`] packs the cells into a `u64` with the
//! first cell in the most significant of its `bits²` bits, so the code reads like its bit
//! string. The black border is not part of the code.
//!
//! The 22 OpenCV predefined dictionaries are embedded from `dictionaries/*.txt` (produced by
//! `scripts/export_dictionaries.py` from OpenCV's own tables) and parsed by the one parser in
//! [`format`](mod@format), which also reads users' files of the same format and OpenCV's dictionary YAML.

mod builtin;
pub mod format;
pub mod generate;
mod lookup;

pub use builtin::{BUILTIN_NAMES, builtin, builtin_all};
pub use format::DictionaryError;
pub use lookup::{Lookup, Match};

/// The largest marker side in bits a [`Code`] can hold (7 × 7 = 49 bits ≤ 64; 8 × 8 = 64).
pub const MAX_BITS: usize = 8;

/// One code: `bits²` cells packed into a `u64`, first cell (top-left) most significant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Code(pub u64);

impl Code {
    /// Builds a code from a row-major grid of cells (`true` = white), top row first.
    pub fn from_cells(cells: &[bool]) -> Code {
        Code(
            cells
                .iter()
                .fold(0u64, |acc, &white| (acc << 1) | u64::from(white)),
        )
    }

    /// The value of cell (`row`, `col`) of a `bits × bits` code: `true` = white.
    pub fn cell(self, bits: usize, row: usize, col: usize) -> bool {
        let index = row * bits + col;
        (self.0 >> (bits * bits - 1 - index)) & 1 == 1
    }

    /// The value of cell (`row`, `col`) of the marker's black square: this `bits × bits` code
    /// inside a black border of `border` cells (`row, col < bits + 2 · border`): `true` = white.
    pub fn square_cell(self, bits: usize, border: usize, row: usize, col: usize) -> bool {
        let inside = |k: usize| (border..border + bits).contains(&k);
        inside(row) && inside(col) && self.cell(bits, row - border, col - border)
    }

    /// The cells as a row-major bit string, top row first, `'1'` = white.
    pub fn to_bit_string(self, bits: usize) -> String {
        (0..bits * bits)
            .map(|i| {
                if self.cell(bits, i / bits, i % bits) {
                    '1'
                } else {
                    '0'
                }
            })
            .collect()
    }

    /// The code as seen after the printed marker is turned 90° clockwise `quarter_turns` times.
    ///
    /// Turning the marker clockwise once moves the cell at (row, col) to (col, bits − 1 − row).
    pub fn rotated(self, bits: usize, quarter_turns: usize) -> Code {
        let mut code = self;
        for _ in 0..quarter_turns % 4 {
            let mut cells = vec![false; bits * bits];
            for row in 0..bits {
                for col in 0..bits {
                    cells[col * bits + (bits - 1 - row)] = code.cell(bits, row, col);
                }
            }
            code = Code::from_cells(&cells);
        }
        code
    }

    /// The number of cells in which two codes differ.
    pub fn hamming(self, other: Code) -> u32 {
        (self.0 ^ other.0).count_ones()
    }
}

/// A dictionary of square codes, as OpenCV's `cv::aruco::Dictionary`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dictionary {
    name: String,
    bits: usize,
    codes: Vec<Code>,
    min_distance: u32,
    id_distance: u32,
    max_correction_bits: Option<u32>,
    lookup: LookupCache,
}

/// A dictionary's [`Lookup`], built on its first use and kept: building it costs up to half a
/// millisecond (7x7_1000's 4 000 turned codes), more than a small frame's detection. It is
/// derived from the codes alone, so equality and `Debug` leave it out.
#[derive(Clone, Default)]
struct LookupCache(std::sync::OnceLock<Lookup>);

impl PartialEq for LookupCache {
    fn eq(&self, _: &LookupCache) -> bool {
        true
    }
}

impl std::fmt::Debug for LookupCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.get().is_some() {
            "built"
        } else {
            "not built"
        })
    }
}

/// The most codes a dictionary holds: twice AprilTag's largest family (tagStandard52h13, 48 714
/// codes), and a bound on the minimum-distance search, which compares codes pairwise where
/// their neighbourhoods are too wide to search.
pub const MAX_CODES: usize = 100_000;

impl Dictionary {
    /// Builds a dictionary from codes; computes its minimum distance (rotations included).
    ///
    /// Fails when `bits` is 0 or larger than [`MAX_BITS`], when there are no codes or more than
    /// [`MAX_CODES`], or when a code has bits set beyond `bits²`.
    pub fn new(name: &str, bits: usize, codes: Vec<Code>) -> Result<Dictionary, DictionaryError> {
        if bits == 0 || bits > MAX_BITS {
            return Err(DictionaryError::Invalid {
                source_name: name.to_string(),
                reason: format!("bits {bits} is out of range; allowed 1..={MAX_BITS}"),
            });
        }
        if codes.is_empty() {
            return Err(DictionaryError::Invalid {
                source_name: name.to_string(),
                reason: "the dictionary has no codes".to_string(),
            });
        }
        if codes.len() > MAX_CODES {
            return Err(DictionaryError::Invalid {
                source_name: name.to_string(),
                reason: format!(
                    "{} codes; allowed at most {MAX_CODES} (AprilTag's largest family holds 48 714)",
                    codes.len()
                ),
            });
        }
        let n = bits * bits;
        if n < 64 && codes.iter().any(|c| c.0 >> n != 0) {
            return Err(DictionaryError::Invalid {
                source_name: name.to_string(),
                reason: format!("a code has more than {n} bits"),
            });
        }
        // The pairs' distance once, for both figures (it is the costly part).
        let id_distance = id_distance(bits, &codes);
        let min_distance = own_distance(bits, &codes).min(id_distance);
        Ok(Dictionary {
            name: name.to_string(),
            bits,
            codes,
            min_distance,
            id_distance,
            max_correction_bits: None,
            lookup: LookupCache::default(),
        })
    }

    /// Records the `maxCorrectionBits` OpenCV states for this dictionary (informational).
    pub fn with_max_correction_bits(mut self, bits: Option<u32>) -> Dictionary {
        self.max_correction_bits = bits;
        self
    }

    /// The dictionary's name (`4x4_50`, `apriltag_36h11`, or a user's name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Marker side in bits (cells), border excluded.
    pub fn bits(&self) -> usize {
        self.bits
    }

    /// The number of codes (ids `0..len()`).
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// Whether the dictionary has no codes (never true for a constructed dictionary).
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }

    /// The code of `id`, if the dictionary has it.
    pub fn code(&self, id: usize) -> Option<Code> {
        self.codes.get(id).copied()
    }

    /// All codes, id 0 first.
    pub fn codes(&self) -> &[Code] {
        &self.codes
    }

    /// Minimum Hamming distance including rotations (see [`min_distance`]).
    pub fn min_distance(&self) -> u32 {
        self.min_distance
    }

    /// Minimum Hamming distance between different ids, in any rotation (see [`id_distance`]):
    /// what tells one id from another; [`Dictionary::min_distance`] also counts a code against
    /// its own rotations, which tells its orientation.
    pub fn id_distance(&self) -> u32 {
        self.id_distance
    }

    /// The number of bit errors any code can suffer and still decode uniquely:
    /// ⌊(d − 1) / 2⌋ for minimum distance d.
    pub fn correctable_bits(&self) -> u32 {
        self.min_distance.saturating_sub(1) / 2
    }

    /// OpenCV's `maxCorrectionBits` for this dictionary, where the source stated it.
    pub fn max_correction_bits(&self) -> Option<u32> {
        self.max_correction_bits
    }

    /// A lookup that decodes observed codes back to ids (all rotations, error correction),
    /// built on the first call and shared by every later one (and by the threads that share
    /// the dictionary).
    pub fn lookup(&self) -> &Lookup {
        self.lookup.0.get_or_init(|| Lookup::new(self))
    }
}

/// A dictionary's figures, as `artuga dict list --json` prints them.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Its name.
    pub name: String,
    /// Bits per side.
    pub bits: usize,
    /// Number of codes.
    pub codes: usize,
    /// Minimum Hamming distance, rotations included.
    pub min_distance: u32,
    /// Bit errors every code survives.
    pub correctable_bits: u32,
}

/// One code's bit grid, as `artuga dict show D ID --json` prints it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CodeGrid {
    /// The dictionary's name.
    pub dictionary: String,
    /// The id.
    pub id: usize,
    /// Bits per side.
    pub bits: usize,
    /// The rows from the top, each a string of `0` (black) and `1` (white).
    pub rows: Vec<String>,
}

/// Every code of a dictionary, as `artuga dict show D --json` prints it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CodeList {
    /// Its name.
    pub name: String,
    /// Bits per side.
    pub bits: usize,
    /// Minimum Hamming distance, rotations included.
    pub min_distance: u32,
    /// Each code as a bit string, row-major from the top-left, id 0 first.
    pub codes: Vec<String>,
}

impl Dictionary {
    /// Its figures.
    pub fn summary(&self) -> Summary {
        Summary {
            name: self.name().to_string(),
            bits: self.bits(),
            codes: self.len(),
            min_distance: self.min_distance(),
            correctable_bits: self.correctable_bits(),
        }
    }

    /// The bit grid of `id`, or `None` when the dictionary has no such id.
    pub fn code_grid(&self, id: usize) -> Option<CodeGrid> {
        let code = self.code(id)?;
        let bits = self.bits();
        Some(CodeGrid {
            dictionary: self.name().to_string(),
            id,
            bits,
            rows: (0..bits)
                .map(|r| {
                    (0..bits)
                        .map(|c| if code.cell(bits, r, c) { '1' } else { '0' })
                        .collect()
                })
                .collect(),
        })
    }

    /// Every code as a bit string.
    pub fn code_list(&self) -> CodeList {
        CodeList {
            name: self.name().to_string(),
            bits: self.bits(),
            min_distance: self.min_distance(),
            codes: self
                .codes()
                .iter()
                .map(|c| c.to_bit_string(self.bits()))
                .collect(),
        }
    }
}

/// Our dictionary name for a name written in a file of another tool: ours as it is, OpenCV's
/// `DICT_…` names lower-cased without the prefix, the ArUco library's (`ARUCO_MIP_36h12`,
/// `TAG36h11`, …) mapped to ours.
///
/// ```
/// use artuga::model::dictionary::our_name;
/// assert_eq!(our_name("DICT_4X4_50"), "4x4_50");
/// assert_eq!(our_name("TAG36h11"), "apriltag_36h11");
/// assert_eq!(our_name("5x5_100"), "5x5_100");
/// ```
pub fn our_name(name: &str) -> String {
    match name {
        "ARUCO" => "aruco_original".into(),
        "ARUCO_MIP_36h12" => "aruco_mip_36h12".into(),
        "TAG16h5" => "apriltag_16h5".into(),
        "TAG25h9" => "apriltag_25h9".into(),
        "TAG36h10" => "apriltag_36h10".into(),
        "TAG36h11" => "apriltag_36h11".into(),
        other => other
            .strip_prefix("DICT_")
            .unwrap_or(other)
            .to_ascii_lowercase(),
    }
}

/// Why [`resolve`] found no dictionary.
#[derive(Debug, thiserror::Error)]
pub enum ResolveError {
    /// No dictionary has that name and no file has that path.
    #[error(
        "dict: unknown dictionary '{name}'; allowed: {allowed}, or the path of a dictionary file (artuga .txt or OpenCV .yml)"
    )]
    Unknown {
        /// The name as given.
        name: String,
        /// The predefined names, comma-separated.
        allowed: String,
    },
    /// The dictionary file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The dictionary file is malformed.
    #[error(transparent)]
    Parse(#[from] DictionaryError),
}

/// A predefined dictionary by name, or a dictionary file (artuga text or OpenCV YAML) by path.
pub fn resolve(name_or_path: &str) -> Result<std::sync::Arc<Dictionary>, ResolveError> {
    if let Some(d) = builtin(name_or_path) {
        return Ok(d);
    }
    let path = std::path::Path::new(name_or_path);
    if path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|source| ResolveError::Read {
            path: name_or_path.to_string(),
            source,
        })?;
        return Ok(std::sync::Arc::new(format::parse_any(name_or_path, &text)?));
    }
    Err(ResolveError::Unknown {
        name: name_or_path.to_string(),
        allowed: BUILTIN_NAMES.join(", "),
    })
}

/// Minimum Hamming distance of a set of codes, rotations included.
///
/// The minimum over (a) every pair of distinct codes and every rotation of one of them, and (b)
/// every code against its own three non-trivial rotations (a code that looks like itself turned
/// cannot tell its orientation). A dictionary of one code reports (b) alone.
///
/// Computed as `min(`(b)`, `[`id_distance`]`)`, so in the time [`id_distance`] takes.
pub fn min_distance(bits: usize, codes: &[Code]) -> u32 {
    own_distance(bits, codes).min(id_distance(bits, codes))
}

/// [`min_distance`]'s part (b): the least distance of a code to its own rotations.
fn own_distance(bits: usize, codes: &[Code]) -> u32 {
    codes
        .iter()
        .flat_map(|c| (1..4).map(move |k| c.hamming(c.rotated(bits, k))))
        .min()
        .unwrap_or(u32::MAX)
}

/// Minimum Hamming distance between two different codes of a set, any rotation of one against
/// the other ([`min_distance`]'s part (a)); `u32::MAX` for a single code.
///
/// Exact, and linear in the number of codes where that is cheaper than comparing every pair:
/// every rotation of every code goes into a hash map, then for r = 0, 1, 2, … each code's
/// neighbours at distance exactly r (the C(bits², r) codes that differ in r cells) are looked
/// up; the first r with a neighbour that is another id's rotation is the distance. Many codes
/// force a small distance (they cannot all be far apart in 2^(bits²) codes), so large
/// dictionaries stop at a small r. When the next radius would cost more than the n²/2 pair
/// comparisons, a lookup counted as 32 of them (small or well-spread dictionaries, such as the
/// predefined ones), the pairs are compared instead.
pub fn id_distance(bits: usize, codes: &[Code]) -> u32 {
    // A hash-map lookup (hashing, a cache miss) costs about as much as this many pair
    // comparisons (an XOR and a popcount each): measured on a well-spread 100 000-code 8x8
    // dictionary, where counting them alike let the search run for 160 s before it gave up.
    const LOOKUP_COST: f64 = 32.0;
    let n = codes.len();
    if n < 2 {
        return u32::MAX;
    }
    let cells = bits * bits;
    let pairs = (n as f64) * (n as f64 - 1.0) / 2.0 * 4.0;
    // Each rotation's value → up to two distinct ids holding it (two are enough to tell
    // "another id" from "this id's own rotation").
    const NONE: u32 = u32::MAX;
    let mut table: rustc_hash::FxHashMap<u64, [u32; 2]> = rustc_hash::FxHashMap::default();
    let mut spent = 0.0;
    let mut built = false;
    let mut ball = 1.0_f64; // C(cells, r)
    for r in 0..=cells {
        let cost = ball * n as f64 + if built { 0.0 } else { 4.0 * n as f64 };
        if (spent + cost) * LOOKUP_COST > pairs {
            return id_distance_pairwise(bits, codes);
        }
        spent += cost;
        if !built {
            table.reserve(4 * n);
            for (id, code) in codes.iter().enumerate() {
                for k in 0..4 {
                    let slot = table.entry(code.rotated(bits, k).0).or_insert([NONE; 2]);
                    let id = id as u32;
                    if slot[0] == NONE {
                        slot[0] = id;
                    } else if slot[0] != id && slot[1] == NONE {
                        slot[1] = id;
                    }
                }
            }
            built = true;
        }
        let found = codes.iter().enumerate().any(|(id, code)| {
            let id = id as u32;
            any_pattern(cells, r, |flip| {
                table
                    .get(&(code.0 ^ flip))
                    .is_some_and(|slot| slot.iter().any(|&o| o != NONE && o != id))
            })
        });
        if found {
            return r as u32;
        }
        ball = ball * (cells - r) as f64 / (r + 1) as f64;
    }
    // Unreachable in practice (two codes differ in at most bits² cells); kept exact.
    id_distance_pairwise(bits, codes)
}

/// Whether `hit` holds for some word with exactly `r` of its low `cells` bits set (every
/// combination is tried, in lexicographic order of the set positions, until one hits).
fn any_pattern(cells: usize, r: usize, mut hit: impl FnMut(u64) -> bool) -> bool {
    if r > cells {
        return false;
    }
    let mut at: Vec<usize> = (0..r).collect();
    loop {
        let word = at.iter().fold(0u64, |w, &b| w | (1u64 << b));
        if hit(word) {
            return true;
        }
        // The next combination: the rightmost position that can move, moved, the rest after it.
        let Some(i) = (0..r).rev().find(|&i| at[i] < cells - r + i) else {
            return false;
        };
        at[i] += 1;
        for j in i + 1..r {
            at[j] = at[j - 1] + 1;
        }
    }
}

/// [`id_distance`] by comparing every pair (every rotation of one against the other). On
/// x86-64 it runs a build with the `popcnt` instruction when the processor has it, as the
/// decoder's scan does ([`lookup`]): a hostile dictionary of well-spread codes at
/// [`MAX_CODES`] is 2·10¹⁰ comparisons, and the baseline target counts bits with a dozen
/// shifts and masks.
fn id_distance_pairwise(bits: usize, codes: &[Code]) -> u32 {
    let rotations: Vec<[u64; 4]> = codes
        .iter()
        .map(|c| std::array::from_fn(|k| c.rotated(bits, k).0))
        .collect();
    let plain: Vec<u64> = codes.iter().map(|c| c.0).collect();
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("popcnt") {
        // SAFETY: the processor supports `popcnt`, checked just above.
        return unsafe { pairwise_popcnt(&rotations, &plain) };
    }
    pairwise_scan(&rotations, &plain)
}

/// [`id_distance_pairwise`] compiled for processors with `popcnt`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt")]
fn pairwise_popcnt(rotations: &[[u64; 4]], codes: &[u64]) -> u32 {
    pairwise_scan(rotations, codes)
}

/// [`id_distance_pairwise`]'s loop, inlined into each build; stops at 0 (a repeated code).
#[inline(always)]
fn pairwise_scan(rotations: &[[u64; 4]], codes: &[u64]) -> u32 {
    let mut best = u32::MAX;
    for (i, turned) in rotations.iter().enumerate() {
        for &other in &codes[i + 1..] {
            for r in turned {
                best = best.min((r ^ other).count_ones());
            }
        }
        if best == 0 {
            break;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lookup_is_built_once_and_left_out_of_equality_and_debug() {
        let d = builtin("4x4_50").unwrap();
        let fresh = format!("{d:?}");
        let first: *const Lookup = d.lookup();
        assert!(
            std::ptr::eq(first, d.lookup()),
            "a second call rebuilt the lookup"
        );
        // A clone made before the lookup was built equals one made after, and the lookup's
        // thousands of entries never reach a dictionary's Debug text.
        let built = format!("{d:?}");
        assert_eq!(fresh.replace("not built", "built"), built);
        let cloned = (*d).clone();
        assert_eq!(cloned, *d);
        assert_eq!(
            cloned.lookup().decode(d.code(7).unwrap(), 0).map(|m| m.id),
            Some(7)
        );
    }

    #[test]
    fn the_neighbourhood_search_gives_the_pairwise_distances() {
        // Random sets from tiny (pairs are compared) to large (the search stops early), of
        // several sizes; both methods must agree exactly.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for (bits, n) in [
            (2, 3),
            (3, 20),
            (4, 50),
            (4, 3000),
            (5, 800),
            (6, 5000),
            (8, 300),
        ] {
            let mask = if bits * bits == 64 {
                u64::MAX
            } else {
                (1u64 << (bits * bits)) - 1
            };
            let codes: Vec<Code> = (0..n).map(|_| Code(next() & mask)).collect();
            assert_eq!(
                id_distance(bits, &codes),
                id_distance_pairwise(bits, &codes),
                "{bits} bits, {n} codes"
            );
        }
        let mut seen = 0;
        assert!(!any_pattern(6, 2, |w| {
            seen += 1;
            assert_eq!(w.count_ones(), 2);
            false
        }));
        assert_eq!(seen, 15, "C(6, 2)");
        assert!(any_pattern(4, 0, |w| w == 0));
    }

    #[test]
    fn code_round_trips_through_its_bit_string() {
        let cells: Vec<bool> = "1011000011001010".chars().map(|c| c == '1').collect();
        let code = Code::from_cells(&cells);
        assert_eq!(code.to_bit_string(4), "1011000011001010");
        assert!(code.cell(4, 0, 0));
        assert!(!code.cell(4, 0, 1));
    }

    #[test]
    fn four_quarter_turns_are_the_identity_and_one_turn_moves_top_left_to_top_right() {
        let code =
            Code::from_cells(&[true, false, false, false, false, false, false, false, false]);
        let turned = code.rotated(3, 1);
        assert!(
            turned.cell(3, 0, 2),
            "top-left cell goes to top-right after a clockwise turn"
        );
        assert_eq!(code.rotated(3, 4), code);
        assert_eq!(code.rotated(3, 1).rotated(3, 3), code);
    }

    #[test]
    fn min_distance_counts_rotations() {
        // Two codes that are rotations of each other have distance 0.
        let a = Code::from_cells(&[true, false, false, false]);
        let b = a.rotated(2, 1);
        assert_eq!(min_distance(2, &[a, b]), 0);
    }
}
