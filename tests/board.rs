//! The circle board: rendered boards and the order OpenCV uses (the real photos of OpenCV's
//! calibration test set are in the real-data suite, `tests/realdata.rs`).

use artuga::designs::board::CircleBoard;
use artuga::estimation::board_detect::{BoardDetectorConfig, detect_board};

/// No board is found on blank or random images, and the detector never panics on them.
#[test]
fn nothing_is_found_on_blank_or_random_images() {
    use rand_chacha::ChaCha8Rng;
    use rand_core::{Rng, SeedableRng};
    let board = CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false).unwrap();
    let config = BoardDetectorConfig::default();
    for (w, h, v) in [
        (640, 480, 0u8),
        (640, 480, 255),
        (1, 1, 7),
        (8, 8, 100),
        (3, 700, 9),
    ] {
        let image = artuga::model::image::Gray8::filled(w, h, v);
        assert!(
            detect_board(&image, &board, &config).is_none(),
            "{w}x{h} = {v}"
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for k in 0..20 {
        let (w, h) = (16 + 37 * k, 12 + 23 * k);
        let mut image = artuga::model::image::Gray8::filled(w, h, 0);
        for p in image.data.iter_mut() {
            *p = (rng.next_u32() & 0xff) as u8;
        }
        assert!(
            detect_board(&image, &board, &config).is_none(),
            "noise {w}x{h}"
        );
    }
}
