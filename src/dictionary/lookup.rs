//! Decoding observed codes back to ids: all four rotations, with error correction.
//!
//! An exact match is one hash look-up; otherwise one XOR + popcount per rotated code (4 × the
//! dictionary size, a few microseconds for 1000 codes), as OpenCV's `Dictionary::identify`
//! does, keeping the closest code.
//!
//! [`Lookup::decode_with_erasures`] also takes bits that were not read at all (erasures, e.g.
//! cells clipped by glare): the distance counts only the other bits, and a code is accepted when
//! 2 × errors + erasures stays within a budget. A code of minimum distance d decodes uniquely
//! while 2e + f < d (the errors-and-erasures bound of Forney, "Generalized minimum distance
//! decoding", IEEE Trans. IT 12(2), 1966).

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
        Lookup { exact, rotated }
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

    /// The closest code to `observed` on the bits not set in `erased` (bit i of the mask erases
    /// bit i of the code), accepted when 2 × its errors + the number of erasures is at most
    /// `budget`; `None` otherwise. The reported `hamming` counts errors only.
    ///
    /// For `budget` below the dictionary's [`Dictionary::min_distance`] the answer is unique; a
    /// tie for the closest code (possible beyond it) is refused rather than guessed.
    pub fn decode_with_erasures(&self, observed: Code, erased: u64, budget: u32) -> Option<Match> {
        let erasures = erased.count_ones();
        if erased == 0 {
            return self.decode(observed, budget / 2);
        }
        if erasures > budget {
            return None;
        }
        let max_errors = (budget - erasures) / 2;
        let keep = !erased;
        let mut best: Option<(u32, usize)> = None;
        let mut tied = false;
        for (index, r) in self.rotated.iter().enumerate() {
            let distance = ((r ^ observed.0) & keep).count_ones();
            if distance > max_errors {
                continue;
            }
            match best {
                Some((d, _)) if distance > d => {}
                // The same code in another rotation is not a tie (symmetric codes).
                Some((d, b)) if distance == d => tied |= b / 4 != index / 4,
                _ => {
                    best = Some((distance, index));
                    tied = false;
                }
            }
        }
        if tied {
            return None;
        }
        best.map(|(hamming, index)| Match {
            id: index / 4,
            quarter_turns: index % 4,
            hamming,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dictionary::builtin;

    #[test]
    fn erased_bits_are_not_counted_and_spend_the_budget() {
        let d = builtin("6x6_250").unwrap();
        let lookup = d.lookup();
        let bits = d.bits();
        let n = bits * bits;
        let code = d.code(17).unwrap().rotated(bits, 3);
        // Erase 6 bits and flip them (what an erased cell reads does not matter), flip 2 more.
        let erased: u64 = 0b11_1111 << 10;
        let observed = Code(code.0 ^ erased ^ (1 << 1) ^ (1 << (n - 1)));
        let found = lookup.decode_with_erasures(observed, erased, 10).unwrap();
        assert_eq!((found.id, found.quarter_turns, found.hamming), (17, 3, 2));
        // 2 × 2 + 6 = 10: one less in the budget refuses it.
        assert_eq!(lookup.decode_with_erasures(observed, erased, 9), None);
        // Without erasures it is plain error correction.
        assert_eq!(
            lookup
                .decode_with_erasures(Code(code.0 ^ 1), 0, 2)
                .map(|m| m.id),
            Some(17)
        );
    }

    #[test]
    fn with_every_bit_erased_nothing_is_decoded() {
        let d = builtin("4x4_50").unwrap();
        let all = (1u64 << 16) - 1;
        assert_eq!(d.lookup().decode_with_erasures(Code(0), all, 64), None);
    }
}
