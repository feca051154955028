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
        let mut best: Option<(u32, usize)> = None;
        for (index, r) in self.rotated.iter().enumerate() {
            let distance = (r ^ observed.0).count_ones();
            if distance <= max_errors && best.is_none_or(|(d, _)| distance < d) {
                best = Some((distance, index));
                if distance == 1 {
                    break;
                }
            }
        }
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
        let mut best: Option<(u32, usize)> = None;
        for (index, r) in self.rotated.iter().enumerate() {
            let distance = ((r ^ observed.0) & certain).count_ones();
            if distance <= budget && best.is_none_or(|(d, _)| distance < d) {
                best = Some((distance, index));
                if distance == 0 {
                    break;
                }
            }
        }
        // The bits corrected: the errors and the erased cells that differ from the code.
        best.map(|(_, index)| Match {
            id: index / 4,
            quarter_turns: index % 4,
            hamming: (self.rotated[index] ^ observed.0).count_ones(),
        })
    }
}
