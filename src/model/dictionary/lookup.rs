//! Decoding observed codes back to ids: all four rotations, with error correction.
//!
//! An exact match is one hash look-up; otherwise one XOR + popcount per rotated code (4 × the
//! dictionary size, a few microseconds for 1000 codes), as OpenCV's `Dictionary::identify`
//! does, keeping the closest code.

use super::{Code, Dictionary};
use std::collections::HashMap;

/// A decoded code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Match {
    /// The id in the dictionary.
    pub id: usize,
    /// How many clockwise quarter turns of the printed marker give the observed code
    /// (0..=3): the observed code equals `code(id).rotated(bits, quarter_turns)` up to errors.
    pub quarter_turns: usize,
    /// The number of bits that differ from that rotated code.
    pub hamming: u32,
}

/// A per-dictionary decoder, built once (see [`Dictionary::lookup`]).
#[derive(Debug, Clone)]
pub struct Lookup {
    /// The dictionary's minimum distance between different ids, any rotation.
    id_distance: u32,
    exact: HashMap<u64, (usize, usize)>,
    /// Code `i` turned `k` times is at `4 * i + k`.
    rotated: Vec<u64>,
}

impl Lookup {
    /// Builds the lookup for a dictionary.
    pub fn new(dictionary: &Dictionary) -> Lookup {
        let bits = dictionary.bits();
        let mut exact = HashMap::with_capacity(dictionary.len() * 4);
        let mut rotated = Vec::with_capacity(dictionary.len() * 4);
        for (id, code) in dictionary.codes().iter().enumerate() {
            for k in 0..4 {
                let r = code.rotated(bits, k).0;
                rotated.push(r);
                // First (lowest id, fewest turns) wins for symmetric codes.
                exact.entry(r).or_insert((id, k));
            }
        }
        Lookup {
            id_distance: dictionary.id_distance(),
            exact,
            rotated,
        }
    }

    /// Every code in every rotation: code `i` turned `k` quarter turns is at `4 * i + k`.
    pub fn rotated_codes(&self) -> &[u64] {
        &self.rotated
    }

    /// The closest code within `max_errors` bits, in any rotation; `None` if none is that close.
    ///
    /// For `max_errors` up to the dictionary's [`Dictionary::correctable_bits`] the answer is
    /// unique; beyond it the closest code wins (lowest id on a tie).
    pub fn decode(&self, observed: Code, max_errors: u32) -> Option<Match> {
        if let Some(&(id, quarter_turns)) = self.exact.get(&observed.0) {
            return Some(Match {
                id,
                quarter_turns,
                hamming: 0,
            });
        }
        if max_errors == 0 {
            return None;
        }
        let best = nearest(&self.rotated, observed.0, u64::MAX, max_errors, 1);
        best.map(|(hamming, index)| Match {
            id: index / 4,
            quarter_turns: index % 4,
            hamming,
        })
    }

    /// The code that the certain cells of `observed` identify, where `erased` marks the cells
    /// read too close to their threshold to count (erasures).
    ///
    /// A code with `e` errors among the certain cells and `f` erasures is accepted only when
    /// `2e + f < d` (`d` the dictionary's minimum distance between different ids, any rotation,
    /// [`Dictionary::id_distance`]): the errors-and-erasures bound of a code of distance `d`,
    /// under which no other id can be as close, so the answer is unique whatever the erased
    /// cells hold. `e` is also at most
    /// `max_errors`. An observation whose uncertain cells could make it another valid code is so
    /// refused, instead of being read as the nearest one.
    pub fn decode_with_erasures(
        &self,
        observed: Code,
        erased: Code,
        max_errors: u32,
    ) -> Option<Match> {
        let f = erased.0.count_ones();
        if f == 0 {
            return self
                .decode(observed, max_errors)
                .filter(|m| 2 * m.hamming < self.id_distance);
        }
        if f >= self.id_distance {
            return None;
        }
        let budget = ((self.id_distance - 1 - f) / 2).min(max_errors);
        let certain = !erased.0;
        let best = nearest(&self.rotated, observed.0, certain, budget, 0);
        // The bits corrected: the errors and the erased cells that differ from the code.
        best.map(|(_, index)| Match {
            id: index / 4,
            quarter_turns: index % 4,
            hamming: (self.rotated[index] ^ observed.0).count_ones(),
        })
    }
}

/// The first code of `codes` closest to `observed` on the bits of `mask`, within `limit` bits:
/// (distance, index); the scan stops at the first code `stop` bits away or closer.
///
/// This is the decoder's linear scan (4 × the dictionary per uncertain reading). On x86-64 it
/// runs a build with the `popcnt` instruction when the processor has it (every x86-64 processor
/// since 2008): the baseline target counts bits with a dozen shifts and masks instead.
fn nearest(codes: &[u64], observed: u64, mask: u64, limit: u32, stop: u32) -> Option<(u32, usize)> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("popcnt") {
        // SAFETY: the processor supports `popcnt`, checked just above.
        return unsafe { nearest_popcnt(codes, observed, mask, limit, stop) };
    }
    nearest_scan(codes, observed, mask, limit, stop)
}

/// [`nearest`] compiled for processors with `popcnt`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt")]
fn nearest_popcnt(
    codes: &[u64],
    observed: u64,
    mask: u64,
    limit: u32,
    stop: u32,
) -> Option<(u32, usize)> {
    nearest_scan(codes, observed, mask, limit, stop)
}

/// [`nearest`]'s loop, inlined into each build.
#[inline(always)]
fn nearest_scan(
    codes: &[u64],
    observed: u64,
    mask: u64,
    limit: u32,
    stop: u32,
) -> Option<(u32, usize)> {
    let mut best: Option<(u32, usize)> = None;
    for (index, r) in codes.iter().enumerate() {
        let distance = ((r ^ observed) & mask).count_ones();
        if distance <= limit && best.is_none_or(|(d, _)| distance < d) {
            best = Some((distance, index));
            if distance <= stop {
                break;
            }
        }
    }
    best
}
