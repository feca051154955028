//! The circle board: real photos (OpenCV's calibration test set), rendered boards, and the
//! order OpenCV uses.

use artuga::designs::board::CircleBoard;
use artuga::estimation::board_detect::{BoardDetectorConfig, detect_board};
use std::path::PathBuf;

fn realdata() -> PathBuf {
    std::env::var_os("ARTUGA_REALDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/realdata"))
}

/// The numbers of an OpenCV FileStorage matrix's `data: [ … ]`.
fn opencv_matrix_data(text: &str) -> Vec<f64> {
    let start = text.find("data:").expect("a data key") + 5;
    let open = text[start..].find('[').expect("[") + start + 1;
    let close = text[open..].find(']').expect("]") + open;
    text[open..close]
        .split(',')
        .map(|s| s.trim().parse::<f64>().expect("a number"))
        .collect()
}

/// The nine printed boards of OpenCV's calibration test data: every grid is found, in OpenCV's
/// order, and the centres agree with the published ones (OpenCV's own output) within 0.5 px
/// RMS (the bound: two blob-centre estimators on 640 × 480 photos of ~15 px discs).
#[test]
fn the_nine_real_boards_are_found_in_opencvs_order() {
    let dir = realdata().join("cloudcv_acircles");
    assert!(
        dir.is_dir(),
        "{} is missing: the real-photo tests need ../shared/realdata or ARTUGA_REALDATA",
        dir.display()
    );
    let sizes = [
        (7, 13),
        (7, 13),
        (7, 13),
        (5, 5),
        (5, 5),
        (5, 5),
        (3, 9),
        (3, 9),
        (3, 9),
    ];
    let mut worst: f64 = 0.0;
    for (k, &(cols, rows)) in sizes.iter().enumerate() {
        let n = k + 1;
        let image =
            artuga::formats::image::read_gray(&dir.join(format!("acircles{n}.png"))).unwrap();
        let truth_text =
            std::fs::read_to_string(dir.join(format!("gt_opencv/acircles_corners{n}.dat")))
                .unwrap();
        let truth = opencv_matrix_data(&truth_text);
        let board = CircleBoard::new(cols, rows, 20.0, 10.0, 5.0, false).unwrap();
        let found = detect_board(&image, &board, &BoardDetectorConfig::default());
        let Some(found) = found else {
            panic!("acircles{n}.png: grid {cols}x{rows} not found");
        };
        assert_eq!(found.centres.len(), cols * rows);
        let mut sum = 0.0;
        let mut max: f64 = 0.0;
        for (c, t) in found.centres.iter().zip(truth.chunks(2)) {
            let d2 = (c.x - t[0]).powi(2) + (c.y - t[1]).powi(2);
            sum += d2;
            max = max.max(d2.sqrt());
        }
        let rms = (sum / found.centres.len() as f64).sqrt();
        println!(
            "acircles{n}.png {cols}x{rows}: found {}/{}, RMS {rms:.3} px, max {max:.3} px vs OpenCV",
            found.centres.len(),
            cols * rows
        );
        worst = worst.max(rms);
        assert!(
            rms < 0.5,
            "acircles{n}.png: RMS {rms:.3} px from OpenCV's centres"
        );
    }
    println!("worst RMS {worst:.3} px");
}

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
