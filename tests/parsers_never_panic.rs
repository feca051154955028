//! Property tests: the parsers of user data return a value or an error, never panic, whatever
//! the text (random strings, and random edits of valid files).

use artuga::designs::marker::MarkerParams;
use artuga::designs::template;
use artuga::formats::cloud::CloudFormat;
use artuga::model::dictionary::format::{parse_any, parse_opencv_yaml, parse_text};
use artuga::model::units::parse_length_mm;
use artuga::output::print::PageSpec;
use proptest::prelude::*;

const VALID_TEXT: &str =
    "# name: t\n# bits: 3\n# codes: 2\n# min_distance: 3\n101010101\n111000111\n";
const VALID_YAML: &str =
    "%YAML:1.0\nnmarkers: 2\nmarkersize: 3\nmarker_0: \"101010101\"\nmarker_1: \"111000111\"\n";
const VALID_BOARD_YAML: &str = "%YAML:1.0\npattern: asymmetric_circles\ncols: 3\nrows: 5\nspacing_m: 0.02\ndiameter_m: 0.008\nmargin_m: 0.01\n";
const VALID_CHECKER_YAML: &str = "%YAML:1.0\npattern: checkerboard\nsquares_x: 10\nsquares_y: 7\nsquare_m: 0.0231\nmargin_m: 0.02\n";
const VALID_CHECKER_JSON: &str =
    "{\"pattern\": \"checkerboard\", \"squares_x\": 10, \"squares_y\": 7, \"square_m\": 0.0231}";
const VALID_BOARD_JSON: &str = "{\"pattern\": \"asymmetric_circles\", \"cols\": 3, \"rows\": 5, \"spacing_m\": 0.02, \"diameter_m\": 0.008}";
const VALID_TOML: &str =
    "design = \"marker\"\ndict = \"4x4_50\"\nid = 3\nsize = \"50mm\"\nquiet-zone = 1\n";

/// `text` with the byte range `[at, at + len)` replaced by `insert` (on char boundaries).
fn mutate(text: &str, at: usize, len: usize, insert: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let at = at % (chars.len() + 1);
    let end = (at + len).min(chars.len());
    let mut out: String = chars[..at].iter().collect();
    out.push_str(insert);
    out.extend(&chars[end..]);
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn dictionary_parsers_never_panic(text in "\\PC{0,200}") {
        let _ = parse_text("f.txt", &text);
        let _ = parse_opencv_yaml("f.yml", &text);
        let _ = parse_any("f", &text);
    }

    #[test]
    fn edited_dictionary_files_never_panic(at in 0usize..200, len in 0usize..8, insert in "[0-9a-z:#\"_ \\n-]{0,8}") {
        let _ = parse_text("f.txt", &mutate(VALID_TEXT, at, len, &insert));
        let _ = parse_any("f.yml", &mutate(VALID_YAML, at, len, &insert));
    }

    #[test]
    fn config_parsing_never_panics(at in 0usize..200, len in 0usize..8, insert in "\\PC{0,8}") {
        let text = mutate(VALID_TOML, at, len, &insert);
        let _ = template::design_of("c.toml", &text);
        let _ = template::parse::<MarkerParams>("c.toml", &text);
    }

    #[test]
    fn board_files_never_panic(at in 0usize..200, len in 0usize..8, insert in "\\PC{0,8}", text in "\\PC{0,120}") {
        let _ = artuga::designs::board::description::parse("b.yaml", &mutate(VALID_BOARD_YAML, at, len, &insert));
        let _ = artuga::designs::board::description::parse("b.json", &mutate(VALID_BOARD_JSON, at, len, &insert));
        let _ = artuga::designs::board::description::parse("b", &text);
        let _ = artuga::designs::board::description::parse_board("b.yaml", &mutate(VALID_CHECKER_YAML, at, len, &insert));
        let _ = artuga::designs::board::description::parse_board("b.json", &mutate(VALID_CHECKER_JSON, at, len, &insert));
        let _ = artuga::designs::board::description::parse_board("b", &text);
    }

    #[test]
    fn lengths_pages_and_ids_never_panic(text in "\\PC{0,24}") {
        let _ = parse_length_mm("size", &text);
        let _ = PageSpec::parse(&text);
        let _ = artuga::designs::sheet::parse_ids(&text);
    }

    #[test]
    fn cloud_readers_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300), text in "\\PC{0,200}") {
        for format in [CloudFormat::Pcd, CloudFormat::Ply, CloudFormat::Csv] {
            let _ = artuga::formats::cloud::parse("c", &bytes, format);
            let _ = artuga::formats::cloud::parse("c", text.as_bytes(), format);
        }
    }

    #[test]
    fn edited_cloud_files_never_panic(at in 0usize..400, len in 0usize..8, insert in proptest::collection::vec(any::<u8>(), 0..8), cut in 0usize..400, which in 0usize..6) {
        let file = &valid_cloud_files()[which];
        let mut edited = file[..at.min(file.len())].to_vec();
        edited.extend_from_slice(&insert);
        edited.extend_from_slice(&file[(at + len).min(file.len())..]);
        let truncated = &file[..cut.min(file.len())];
        for format in [CloudFormat::Pcd, CloudFormat::Ply, CloudFormat::Csv] {
            let _ = artuga::formats::cloud::parse("c", &edited, format);
            let _ = artuga::formats::cloud::parse("c", truncated, format);
        }
    }
}

/// One small organised cloud with ring and reflectivity in every encoding we write.
fn valid_cloud_files() -> Vec<Vec<u8>> {
    use artuga::formats::cloud::{CloudPoint, Encoding, Fields, PointCloud};
    let mut points: Vec<CloudPoint> = (0..6)
        .map(|k| CloudPoint {
            position: [k as f32 * 0.5, 1.0, -2.25],
            intensity: 100.0 + k as f32,
            ring: (k / 3) as u16,
            reflectivity: 7,
        })
        .collect();
    points[4] = CloudPoint::no_return(1);
    let cloud = PointCloud {
        points,
        width: 3,
        height: 2,
        fields: Fields {
            ring: true,
            reflectivity: true,
        },
    };
    let mut files = Vec::new();
    for format in [CloudFormat::Pcd, CloudFormat::Ply] {
        for encoding in [Encoding::Ascii, Encoding::Binary] {
            files.push(artuga::formats::cloud::to_bytes(&cloud, format, encoding).unwrap());
        }
    }
    files.push(artuga::formats::cloud::pcd::to_bytes_compressed(&cloud).unwrap());
    files
        .push(artuga::formats::cloud::to_bytes(&cloud, CloudFormat::Csv, Encoding::Ascii).unwrap());
    files
}
