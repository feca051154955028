//! The 22 OpenCV predefined dictionaries, embedded from `dictionaries/*.txt`.

use super::{Dictionary, format};
use std::sync::{Arc, OnceLock};

/// Name and embedded text of every predefined dictionary, in OpenCV's enum order.
const FILES: [(&str, &str); 22] = [
    ("4x4_50", include_str!("../../../dictionaries/4x4_50.txt")),
    ("4x4_100", include_str!("../../../dictionaries/4x4_100.txt")),
    ("4x4_250", include_str!("../../../dictionaries/4x4_250.txt")),
    (
        "4x4_1000",
        include_str!("../../../dictionaries/4x4_1000.txt"),
    ),
    ("5x5_50", include_str!("../../../dictionaries/5x5_50.txt")),
    ("5x5_100", include_str!("../../../dictionaries/5x5_100.txt")),
    ("5x5_250", include_str!("../../../dictionaries/5x5_250.txt")),
    (
        "5x5_1000",
        include_str!("../../../dictionaries/5x5_1000.txt"),
    ),
    ("6x6_50", include_str!("../../../dictionaries/6x6_50.txt")),
    ("6x6_100", include_str!("../../../dictionaries/6x6_100.txt")),
    ("6x6_250", include_str!("../../../dictionaries/6x6_250.txt")),
    (
        "6x6_1000",
        include_str!("../../../dictionaries/6x6_1000.txt"),
    ),
    ("7x7_50", include_str!("../../../dictionaries/7x7_50.txt")),
    ("7x7_100", include_str!("../../../dictionaries/7x7_100.txt")),
    ("7x7_250", include_str!("../../../dictionaries/7x7_250.txt")),
    (
        "7x7_1000",
        include_str!("../../../dictionaries/7x7_1000.txt"),
    ),
    (
        "aruco_original",
        include_str!("../../../dictionaries/aruco_original.txt"),
    ),
    (
        "aruco_mip_36h12",
        include_str!("../../../dictionaries/aruco_mip_36h12.txt"),
    ),
    (
        "apriltag_16h5",
        include_str!("../../../dictionaries/apriltag_16h5.txt"),
    ),
    (
        "apriltag_25h9",
        include_str!("../../../dictionaries/apriltag_25h9.txt"),
    ),
    (
        "apriltag_36h10",
        include_str!("../../../dictionaries/apriltag_36h10.txt"),
    ),
    (
        "apriltag_36h11",
        include_str!("../../../dictionaries/apriltag_36h11.txt"),
    ),
];

/// The names of the predefined dictionaries (OpenCV's, lower case, without `DICT_`).
pub const BUILTIN_NAMES: [&str; 22] = {
    let mut names = [""; 22];
    let mut i = 0;
    while i < 22 {
        names[i] = FILES[i].0;
        i += 1;
    }
    names
};

static PARSED: [OnceLock<Arc<Dictionary>>; 22] = [const { OnceLock::new() }; 22];

/// The predefined dictionary called `name`, parsed once and shared; `None` if there is none.
///
/// ```
/// let d = artuga::model::dictionary::builtin("4x4_50").unwrap();
/// assert_eq!((d.bits(), d.len(), d.min_distance()), (4, 50, 4));
/// ```
pub fn builtin(name: &str) -> Option<Arc<Dictionary>> {
    let index = FILES.iter().position(|(n, _)| *n == name)?;
    Some(
        PARSED[index]
            .get_or_init(|| {
                let (name, text) = FILES[index];
                // The embedded files are checked by the test suite; a failure here is a build
                // defect, not user input.
                Arc::new(
                    format::parse_text(&format!("dictionaries/{name}.txt"), text)
                        .expect("embedded dictionary parses"),
                )
            })
            .clone(),
    )
}

/// Every predefined dictionary, in OpenCV's enum order.
pub fn builtin_all() -> Vec<Arc<Dictionary>> {
    BUILTIN_NAMES.iter().filter_map(|n| builtin(n)).collect()
}
