//! The embedded dictionaries: headers agree with the codes, and every code decodes back to
//! its id in all four rotations with up to ⌊(d−1)/2⌋ flipped bits.

use artuga::model::dictionary::{self, BUILTIN_NAMES, Code, min_distance};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// The value of a `# key: value` header line in an embedded dictionary file.
fn header(text: &str, key: &str) -> Option<u64> {
    text.lines()
        .filter_map(|l| l.strip_prefix('#'))
        .filter_map(|l| l.split_once(':'))
        .find(|(k, _)| k.trim() == key)
        .and_then(|(_, v)| v.trim().parse().ok())
}

#[test]
fn there_are_the_22_opencv_dictionaries() {
    assert_eq!(BUILTIN_NAMES.len(), 22);
    for name in BUILTIN_NAMES {
        assert!(dictionary::builtin(name).is_some(), "{name}");
    }
    assert!(dictionary::builtin("DICT_4X4_50").is_none());
}

#[test]
fn every_header_states_the_recomputed_minimum_distance_and_code_count() {
    let root = env!("CARGO_MANIFEST_DIR");
    for name in BUILTIN_NAMES {
        let text = std::fs::read_to_string(format!("{root}/dictionaries/{name}.txt")).unwrap();
        let codes: Vec<Code> = text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
            .map(|l| Code::from_cells(&l.trim().chars().map(|c| c == '1').collect::<Vec<_>>()))
            .collect();
        let bits = header(&text, "bits").unwrap() as usize;
        assert_eq!(
            header(&text, "codes").unwrap() as usize,
            codes.len(),
            "{name}"
        );
        // Independent recomputation, not the parser's cached value.
        assert_eq!(
            header(&text, "min_distance").unwrap() as u32,
            min_distance(bits, &codes),
            "{name}"
        );
        let parsed = dictionary::builtin(name).unwrap();
        assert_eq!(
            parsed.codes(),
            &codes[..],
            "{name}: the parser reads what the file says"
        );
    }
}

#[test]
fn known_opencv_facts_hold() {
    // Facts about OpenCV's tables that do not depend on our export script.
    let expect = [
        ("4x4_50", 4, 50),
        ("5x5_1000", 5, 1000),
        ("6x6_250", 6, 250),
        ("7x7_1000", 7, 1000),
        ("aruco_original", 5, 1024),
        ("aruco_mip_36h12", 6, 250),
        ("apriltag_16h5", 4, 30),
        ("apriltag_25h9", 5, 35),
        ("apriltag_36h10", 6, 2320),
        ("apriltag_36h11", 6, 587),
    ];
    for (name, bits, len) in expect {
        let d = dictionary::builtin(name).unwrap();
        assert_eq!((d.bits(), d.len()), (bits, len), "{name}");
    }
    // The AprilTag families' names state their minimum distance.
    for (name, distance) in [
        ("apriltag_16h5", 5),
        ("apriltag_25h9", 9),
        ("apriltag_36h10", 10),
        ("apriltag_36h11", 11),
    ] {
        assert_eq!(
            dictionary::builtin(name).unwrap().min_distance(),
            distance,
            "{name}"
        );
    }
    // OpenCV's 4x4_50 id 0 is bytes 181, 50: 1011 0101 0011 0010.
    assert_eq!(
        dictionary::builtin("4x4_50")
            .unwrap()
            .code(0)
            .unwrap()
            .to_bit_string(4),
        "1011010100110010"
    );
}

#[test]
fn every_code_decodes_in_every_rotation_with_up_to_the_correctable_errors() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut decoded = 0usize;
    for d in dictionary::builtin_all() {
        let bits = d.bits();
        let n = bits * bits;
        let t = d.correctable_bits();
        let lookup = d.lookup();
        for (id, code) in d.codes().iter().enumerate() {
            for k in 0..4 {
                let turned = code.rotated(bits, k);
                for errors in 0..=t {
                    // Flip `errors` distinct random cells.
                    let mut flipped = turned.0;
                    let mut chosen = 0u64;
                    while chosen.count_ones() < errors {
                        chosen |= 1 << (rng.next_u64() % n as u64);
                    }
                    flipped ^= chosen;
                    let found = lookup.decode(Code(flipped), t).unwrap_or_else(|| {
                        panic!(
                            "{} id {id} turn {k} with {errors} errors not decoded",
                            d.name()
                        )
                    });
                    assert_eq!(found.id, id, "{} turn {k} errors {errors}", d.name());
                    assert_eq!(found.hamming, errors, "{} id {id}", d.name());
                    // A symmetric code may report another turn that gives the same picture.
                    assert_eq!(
                        code.rotated(bits, found.quarter_turns),
                        turned,
                        "{} id {id}",
                        d.name()
                    );
                    decoded += 1;
                }
            }
        }
    }
    assert!(decoded > 100_000, "decoded {decoded}");
}

#[test]
fn a_code_beyond_the_correction_radius_is_not_forced_onto_an_id() {
    let d = dictionary::builtin("7x7_50").unwrap();
    let lookup = d.lookup();
    let code = d.code(3).unwrap();
    // Flipping every cell is far from everything at the correctable radius.
    let inverted = Code(!code.0 & ((1u64 << 49) - 1));
    let result = lookup.decode(inverted, d.correctable_bits());
    if let Some(m) = result {
        assert!(m.hamming <= d.correctable_bits());
        assert_ne!(m.id, 3);
    }
    assert_eq!(lookup.decode(code, 0).map(|m| m.id), Some(3));
}
