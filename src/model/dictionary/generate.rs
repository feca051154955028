//! Seeded dictionary generation that maximises the minimum distance, rotations included.
//!
//! The stochastic search of Garrido-Jurado et al., "Automatic generation and detection of
//! highly reliable fiducial markers under occlusion" (Pattern Recognition 47(6), 2014), as
//! ArUco and OpenCV's `extendDictionary` use it: start from the theoretical bound
//! τ = 2·⌊4C/3⌋ with C = ⌊n²/4⌋, draw random codes, accept one whose distance to every accepted
//! code and to its own rotations is at least τ; after too many unproductive draws lower τ to the
//! best distance seen in that round and accept that best code.

use super::{Code, Dictionary, DictionaryError, MAX_BITS};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// What to generate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GenerateConfig {
    /// Name written in the file header.
    pub name: String,
    /// Marker side in bits (2..=8).
    pub bits: usize,
    /// Number of codes (≥ 1).
    pub count: usize,
    /// Seed of the random search; the same seed gives the same dictionary.
    pub seed: u64,
    /// Unproductive draws before τ is lowered (default 5000, as OpenCV).
    pub patience: usize,
}

impl GenerateConfig {
    /// A configuration with the default patience (5000 draws).
    pub fn new(name: &str, bits: usize, count: usize, seed: u64) -> GenerateConfig {
        GenerateConfig {
            name: name.to_string(),
            bits,
            count,
            seed,
            patience: 5000,
        }
    }
}

/// The distance of `candidate` to its own rotations and to every rotation of `accepted`.
fn distance_to(bits: usize, candidate: Code, accepted_rotations: &[u64]) -> u32 {
    let self_distance = (1..4)
        .map(|k| candidate.hamming(candidate.rotated(bits, k)))
        .min()
        .unwrap_or(u32::MAX);
    accepted_rotations
        .iter()
        .map(|r| (r ^ candidate.0).count_ones())
        .fold(self_distance, u32::min)
}

/// The most codes one generation makes: ten times OpenCV's largest predefined dictionaries
/// (1000 codes), and a bound on what the greedy search (each candidate against every code
/// kept) and its tables take, where an unbounded count asked for 3.2 GB at once.
pub const MAX_GENERATED: usize = 10_000;

/// Generates a dictionary; its [`Dictionary::min_distance`] is the distance reached.
///
/// ```
/// use artuga::model::dictionary::generate::{generate, GenerateConfig};
/// let d = generate(&GenerateConfig::new("mine", 4, 10, 1)).unwrap();
/// assert_eq!(d.len(), 10);
/// assert!(d.min_distance() >= 4);
/// ```
pub fn generate(config: &GenerateConfig) -> Result<Dictionary, DictionaryError> {
    let invalid = |reason: String| DictionaryError::Invalid {
        source_name: "dict generate".to_string(),
        reason,
    };
    if !(2..=MAX_BITS).contains(&config.bits) {
        return Err(invalid(format!(
            "bits {} is out of range; allowed 2..={MAX_BITS}",
            config.bits
        )));
    }
    if config.count == 0 {
        return Err(invalid("count must be at least 1".to_string()));
    }
    let n = config.bits * config.bits;
    let cap = if n >= 64 {
        MAX_GENERATED
    } else {
        ((1usize << n) / 4).min(MAX_GENERATED)
    };
    if config.count > cap {
        return Err(invalid(format!(
            "count {} is out of range; allowed 1..={cap} (a quarter of the {bits}x{bits} codes, distinct under rotation, and at most {MAX_GENERATED})",
            config.count,
            bits = config.bits
        )));
    }
    let mask = if n >= 64 { u64::MAX } else { (1u64 << n) - 1 };
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let c = (n / 4) as u32;
    let mut tau = 2 * (4 * c / 3);
    let mut codes: Vec<Code> = Vec::with_capacity(config.count);
    let mut rotations: Vec<u64> = Vec::with_capacity(config.count * 4);
    let mut unproductive = 0usize;
    let mut best: Option<(u32, Code)> = None;
    while codes.len() < config.count {
        let candidate = Code(rng.next_u64() & mask);
        let distance = distance_to(config.bits, candidate, &rotations);
        let accepted = if distance >= tau && distance > 0 {
            Some(candidate)
        } else {
            unproductive += 1;
            if distance > 0 && best.is_none_or(|(d, _)| distance > d) {
                best = Some((distance, candidate));
            }
            if unproductive >= config.patience {
                unproductive = 0;
                let Some((d, code)) = best.take() else {
                    return Err(invalid(format!(
                        "only {} codes of {bits}x{bits} bits can be told apart in every rotation; asked for {}",
                        codes.len(),
                        config.count,
                        bits = config.bits
                    )));
                };
                tau = d;
                Some(code)
            } else {
                None
            }
        };
        if let Some(code) = accepted {
            unproductive = 0;
            best = None;
            codes.push(code);
            rotations.extend((0..4).map(|k| code.rotated(config.bits, k).0));
        }
    }
    Dictionary::new(&config.name, config.bits, codes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_dictionary_and_another_seed_another() {
        let a = generate(&GenerateConfig::new("a", 5, 20, 7)).unwrap();
        let b = generate(&GenerateConfig::new("a", 5, 20, 7)).unwrap();
        let c = generate(&GenerateConfig::new("a", 5, 20, 8)).unwrap();
        assert_eq!(a.codes(), b.codes());
        assert_ne!(a.codes(), c.codes());
    }

    #[test]
    fn generated_5x5_100_reaches_at_least_opencvs_distance() {
        // OpenCV's predefined 5x5_100 has minimum distance 7 (dictionaries/5x5_100.txt); the same
        // search must do at least as well, or the generator is not doing its job.
        let d = generate(&GenerateConfig::new("g", 5, 100, 1)).unwrap();
        assert!(d.min_distance() >= 7, "reached {}", d.min_distance());
    }

    #[test]
    fn impossible_requests_are_refused() {
        assert!(generate(&GenerateConfig::new("g", 1, 2, 1)).is_err());
        assert!(generate(&GenerateConfig::new("g", 2, 5, 1)).is_err());
        assert!(generate(&GenerateConfig::new("g", 4, 0, 1)).is_err());
    }
}
