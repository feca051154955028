//! The board description files: `board.json` and `board.yaml` (OpenCV FileStorage layout), both
//! written by `artuga make board` and both read by `artuga detect-board` and `artuga calibrate`.

use super::{AprilGrid, Board, Charuco, Checkerboard, CircleBoard};
use crate::error::Error;

/// The frame and units line every board file states.
pub const FRAME: &str = "board frame: origin at circle (row 0, col 0) = top-left as printed, x along a row, y down the rows, z into the board; metres";

/// `board.json`: the pattern, its OpenCV call and the object points.
pub fn to_json(board: &CircleBoard) -> Vec<u8> {
    let points: Vec<[f64; 3]> = board
        .object_points_m()
        .iter()
        .map(|p| [p.x, p.y, p.z])
        .collect();
    let value = serde_json::json!({
        "pattern": "asymmetric_circles",
        "cols": board.cols(),
        "rows": board.rows(),
        "spacing_m": board.spacing_mm() / 1000.0,
        "diameter_m": board.diameter_mm() / 1000.0,
        "margin_m": board.margin_mm() / 1000.0,
        "opencv": format!(
            "cv2.findCirclesGrid(img, ({}, {}), flags=cv2.CALIB_CB_ASYMMETRIC_GRID)",
            board.cols(), board.rows()
        ),
        "point_formula": "index i*cols + j: ((2j + i mod 2) * spacing, i * spacing, 0)",
        "frame": FRAME,
        "object_points_m": points,
    });
    let mut bytes = serde_json::to_vec_pretty(&value).expect("JSON");
    bytes.push(b'\n');
    bytes
}

/// `board.yaml`: the same in OpenCV's FileStorage YAML (`cv2.FileStorage("board.yaml", 0)`).
pub fn to_yaml(board: &CircleBoard) -> Vec<u8> {
    let mut s = String::from("%YAML:1.0\n---\n");
    s.push_str(&format!("# {FRAME}\n"));
    s.push_str("pattern: asymmetric_circles\n");
    s.push_str(&format!("cols: {}\nrows: {}\n", board.cols(), board.rows()));
    s.push_str(&format!(
        "spacing_m: {}\ndiameter_m: {}\nmargin_m: {}\n",
        board.spacing_mm() / 1000.0,
        board.diameter_mm() / 1000.0,
        board.margin_mm() / 1000.0
    ));
    s.push_str(&format!(
        "object_points: !!opencv-matrix\n   rows: {}\n   cols: 3\n   dt: d\n   data: [",
        board.count()
    ));
    let numbers: Vec<String> = board
        .object_points_m()
        .iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .map(|v| format!("{v}"))
        .collect();
    s.push_str(&numbers.join(", "));
    s.push_str("]\n");
    s.into_bytes()
}

/// `kalibr_target.yaml`: the board as a Kalibr calibration target (`kalibr_calibrate_cameras
/// --target kalibr_target.yaml`): `target_type: 'circlegrid'`, `targetCols` circles per row,
/// `targetRows` rows, `spacingMeters` and `asymmetricGrid: True`. Kalibr's asymmetric grid
/// puts circle (row r, column c) at ((2c + r mod 2) · spacing, r · spacing), OpenCV's layout
/// and ours, so the spacing is the same number as `spacing_m` in `board.json`.
pub fn to_kalibr(board: &CircleBoard) -> Vec<u8> {
    format!(
        "# Kalibr calibration target (kalibr_calibrate_cameras --target); {FRAME}\ntarget_type: 'circlegrid'\ntargetCols: {}\ntargetRows: {}\nspacingMeters: {}\nasymmetricGrid: True\n",
        board.cols(),
        board.rows(),
        board.spacing_mm() / 1000.0
    )
    .into_bytes()
}

/// The checkerboard's frame line.
pub const CHECKER_FRAME: &str = "board frame: origin at inner corner (row 0, col 0) = top-left inner corner as printed, x along a row, y down the rows, z into the board; metres";

/// The checkerboard's object points as the numbers of a row-major n × 3 matrix.
fn point_numbers(points: &[nalgebra::Point3<f64>]) -> Vec<String> {
    points
        .iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .map(|v| format!("{v}"))
        .collect()
}

/// A checkerboard's `board.json`: squares, inner corners (OpenCV's pattern size), the square
/// size, the OpenCV call and the inner corners' object points in OpenCV's order.
pub fn checker_to_json(board: &Checkerboard) -> Vec<u8> {
    let points: Vec<[f64; 3]> = board
        .object_points_m()
        .iter()
        .map(|p| [p.x, p.y, p.z])
        .collect();
    let (iw, ih) = board.inner();
    let value = serde_json::json!({
        "pattern": "checkerboard",
        "squares_x": board.cols(),
        "squares_y": board.rows(),
        "inner_corners": [iw, ih],
        "square_m": (board.square_mm() * 1e9).round() / 1e12,
        "margin_m": (board.margin_mm() * 1e9).round() / 1e12,
        "opencv": format!("cv2.findChessboardCornersSB(img, ({iw}, {ih}))"),
        "point_formula": "index i*(squares_x - 1) + j: (j * square, i * square, 0)",
        "frame": CHECKER_FRAME,
        "object_points_m": points,
    });
    let mut bytes = serde_json::to_vec_pretty(&value).expect("JSON");
    bytes.push(b'\n');
    bytes
}

/// A checkerboard's `board.yaml` (OpenCV FileStorage).
pub fn checker_to_yaml(board: &Checkerboard) -> Vec<u8> {
    let (iw, ih) = board.inner();
    let mut s = String::from("%YAML:1.0\n---\n");
    s.push_str(&format!("# {CHECKER_FRAME}\n"));
    s.push_str("pattern: checkerboard\n");
    s.push_str(&format!(
        "squares_x: {}\nsquares_y: {}\ninner_corners_x: {iw}\ninner_corners_y: {ih}\n",
        board.cols(),
        board.rows()
    ));
    s.push_str(&format!(
        "square_m: {}\nmargin_m: {}\n",
        (board.square_mm() * 1e9).round() / 1e12,
        (board.margin_mm() * 1e9).round() / 1e12
    ));
    s.push_str(&format!(
        "object_points: !!opencv-matrix\n   rows: {}\n   cols: 3\n   dt: d\n   data: [",
        board.count()
    ));
    s.push_str(&point_numbers(&board.object_points_m()).join(", "));
    s.push_str("]\n");
    s.into_bytes()
}

/// A checkerboard's `kalibr_target.yaml`: `target_type: 'checkerboard'`, `targetCols` and
/// `targetRows` the inner corners (Kalibr counts corners, not squares), `rowSpacingMeters` and
/// `colSpacingMeters` the square size.
pub fn checker_to_kalibr(board: &Checkerboard) -> Vec<u8> {
    let (iw, ih) = board.inner();
    let s = (board.square_mm() * 1e9).round() / 1e12;
    format!(
        "# Kalibr calibration target (kalibr_calibrate_cameras --target); {CHECKER_FRAME}\ntarget_type: 'checkerboard'\ntargetCols: {iw}\ntargetRows: {ih}\nrowSpacingMeters: {s}\ncolSpacingMeters: {s}\n"
    )
    .into_bytes()
}

/// The AprilGrid's frame line (Kalibr's frame).
pub const APRILGRID_FRAME: &str = "board frame (Kalibr's): origin at tag 0's bottom-left corner = bottom-left of the printed grid, x along a row of tags, y up the rows as printed, z out of the face; metres";

/// Millimetres as metres, rounded to 1e-12 m (so that files show 0.088, not 0.08800000000000001).
fn metres(mm: f64) -> f64 {
    (mm * 1e9).round() / 1e12
}

/// An AprilGrid's `board.json`: Kalibr's parameters, the dictionary, the point and corner
/// numbering, and the grid points' object points in Kalibr's order.
pub fn aprilgrid_to_json(board: &AprilGrid) -> Vec<u8> {
    let points: Vec<[f64; 3]> = board
        .object_points_m()
        .iter()
        .map(|p| [p.x, p.y, p.z])
        .collect();
    let tags: Vec<[usize; 4]> = (0..board.count())
        .map(|id| board.tag_point_ids(id).expect("id in range"))
        .collect();
    let value = serde_json::json!({
        "pattern": "aprilgrid",
        "tag_cols": board.cols(),
        "tag_rows": board.rows(),
        "tag_size_m": metres(board.tag_mm()),
        "tag_spacing": board.spacing(),
        "margin_m": metres(board.margin_mm()),
        "dictionary": super::aprilgrid::DICTIONARY,
        "border_cells": super::aprilgrid::BORDER_CELLS,
        "kalibr": format!(
            "target_type: aprilgrid, tagCols: {}, tagRows: {}, tagSize: {}, tagSpacing: {}",
            board.cols(), board.rows(), metres(board.tag_mm()), board.spacing()
        ),
        "point_formula": "index r*(2*tag_cols) + c: (floor(c/2)*(1 + tag_spacing)*tag_size + (c mod 2)*tag_size, the same with r, 0)",
        "tag_corners": "tag id: points base, base+1, base+2*tag_cols+1, base+2*tag_cols (its bottom-left, bottom-right, top-right, top-left as printed), base = floor(id/tag_cols)*4*tag_cols + (id mod tag_cols)*2",
        "frame": APRILGRID_FRAME,
        "tag_point_ids": tags,
        "object_points_m": points,
    });
    let mut bytes = serde_json::to_vec_pretty(&value).expect("JSON");
    bytes.push(b'\n');
    bytes
}

/// An AprilGrid's `board.yaml` (OpenCV FileStorage).
pub fn aprilgrid_to_yaml(board: &AprilGrid) -> Vec<u8> {
    let mut s = String::from("%YAML:1.0\n---\n");
    s.push_str(&format!("# {APRILGRID_FRAME}\n"));
    s.push_str("pattern: aprilgrid\n");
    s.push_str(&format!(
        "tag_cols: {}\ntag_rows: {}\ntag_size_m: {}\ntag_spacing: {}\nmargin_m: {}\ndictionary: {}\nborder_cells: {}\n",
        board.cols(),
        board.rows(),
        metres(board.tag_mm()),
        board.spacing(),
        metres(board.margin_mm()),
        super::aprilgrid::DICTIONARY,
        super::aprilgrid::BORDER_CELLS
    ));
    s.push_str(&format!(
        "object_points: !!opencv-matrix\n   rows: {}\n   cols: 3\n   dt: d\n   data: [",
        board.point_count()
    ));
    s.push_str(&point_numbers(&board.object_points_m()).join(", "));
    s.push_str("]\n");
    s.into_bytes()
}

/// An AprilGrid's `kalibr_target.yaml`: `target_type: 'aprilgrid'`, `tagCols`, `tagRows`,
/// `tagSize` (m) and `tagSpacing` (the ratio), as Kalibr's target files name them.
pub fn aprilgrid_to_kalibr(board: &AprilGrid) -> Vec<u8> {
    format!(
        "# Kalibr calibration target (kalibr_calibrate_cameras --target); {APRILGRID_FRAME}\ntarget_type: 'aprilgrid'\ntagCols: {}\ntagRows: {}\ntagSize: {}\ntagSpacing: {}\n",
        board.cols(),
        board.rows(),
        metres(board.tag_mm()),
        board.spacing()
    )
    .into_bytes()
}

/// The ChArUco board's frame line (OpenCV's object frame).
pub const CHARUCO_FRAME: &str = "board frame (OpenCV's CharucoBoard): origin at the outer top-left corner of the chessboard as printed, x along a row, y down the rows, z into the board; metres";

/// What a ChArUco board's files say about Kalibr.
pub const CHARUCO_KALIBR: &str = "Kalibr has no ChArUco target type (mainline: aprilgrid, checkerboard, circlegrid): no kalibr_target.yaml";

/// Each marker's four object corners (board frame, metres): top-left, top-right, bottom-right,
/// bottom-left as printed, OpenCV's `getObjPoints()`.
fn charuco_marker_points(board: &Charuco) -> Vec<[[f64; 3]; 4]> {
    (0..board.marker_count())
        .map(|id| {
            board
                .marker_corners_mm(id)
                .map(|p| [metres(p.x), metres(p.y), 0.0])
        })
        .collect()
}

/// A ChArUco board's `board.json`: OpenCV's CharucoBoard parameters and call, the numbering,
/// the markers' object corners and the ChArUco corners' object points in OpenCV's order.
pub fn charuco_to_json(board: &Charuco) -> Vec<u8> {
    let points: Vec<[f64; 3]> = board
        .object_points_m()
        .iter()
        .map(|p| [p.x, p.y, p.z])
        .collect();
    let (iw, ih) = board.inner();
    let value = serde_json::json!({
        "pattern": "charuco",
        "squares_x": board.cols(),
        "squares_y": board.rows(),
        "square_m": metres(board.square_mm()),
        "marker_m": metres(board.marker_mm()),
        "dictionary": board.dictionary().name(),
        "legacy": board.legacy(),
        "margin_m": metres(board.margin_mm()),
        "inner_corners": [iw, ih],
        "opencv": board.opencv_call(),
        "point_formula": "ChArUco corner id i*(squares_x - 1) + j: ((j + 1) * square, (i + 1) * square, 0)",
        "marker_order": "marker ids 0.. in the white squares, row by row from the top, left to right",
        "kalibr": CHARUCO_KALIBR,
        "frame": CHARUCO_FRAME,
        "marker_corners_m": charuco_marker_points(board),
        "object_points_m": points,
    });
    let mut bytes = serde_json::to_vec_pretty(&value).expect("JSON");
    bytes.push(b'\n');
    bytes
}

/// A ChArUco board's `board.yaml` (OpenCV FileStorage).
pub fn charuco_to_yaml(board: &Charuco) -> Vec<u8> {
    let mut s = String::from("%YAML:1.0\n---\n");
    s.push_str(&format!("# {CHARUCO_FRAME}\n# {CHARUCO_KALIBR}\n"));
    s.push_str("pattern: charuco\n");
    s.push_str(&format!(
        "squares_x: {}\nsquares_y: {}\nsquare_m: {}\nmarker_m: {}\ndictionary: {}\nlegacy: {}\nmargin_m: {}\n",
        board.cols(),
        board.rows(),
        metres(board.square_mm()),
        metres(board.marker_mm()),
        board.dictionary().name(),
        u8::from(board.legacy()),
        metres(board.margin_mm())
    ));
    s.push_str(&format!(
        "object_points: !!opencv-matrix\n   rows: {}\n   cols: 3\n   dt: d\n   data: [",
        board.corner_count()
    ));
    s.push_str(&point_numbers(&board.object_points_m()).join(", "));
    s.push_str("]\n");
    s.into_bytes()
}

/// A ChArUco board's `opencv_board.json`: OpenCV's CharucoBoard parameters (`size`,
/// `squareLength`, `markerLength`, `dictionary` as its `DICT_` constant, `legacyPattern`),
/// and the same markers as a generic `cv2.aruco.Board` (`objPoints`, `ids`), as the
/// spatial array's `opencv_board.json` gives them.
pub fn charuco_to_opencv(board: &Charuco) -> Vec<u8> {
    let value = serde_json::json!({
        "usage": format!("{} (objPoints and ids: cv2.aruco.Board(np.array(objPoints, np.float32), dictionary, np.array(ids)))", board.opencv_call()),
        "size": [board.cols(), board.rows()],
        "squareLength": metres(board.square_mm()),
        "markerLength": metres(board.marker_mm()),
        "dictionary": format!("DICT_{}", board.dictionary().name().to_ascii_uppercase()),
        "legacyPattern": board.legacy(),
        "ids": (0..board.marker_count()).collect::<Vec<_>>(),
        "objPoints": charuco_marker_points(board),
        "chessboardCorners": board.object_points_m().iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
    });
    let mut bytes = serde_json::to_vec_pretty(&value).expect("JSON");
    bytes.push(b'\n');
    bytes
}

/// Reads a board file of any pattern (`board.json` or `board.yaml`): the `pattern` key picks
/// the reader (`asymmetric_circles` when it is missing, as older files have none).
pub fn parse_board(path: &str, text: &str) -> Result<Board, Error> {
    let bad = |message: String| Error::invalid("board", format!("{path}: {message}"));
    let json = text.trim_start().starts_with('{');
    let pattern = if json {
        serde_json::from_str::<serde_json::Value>(text)
            .ok()
            .and_then(|v| {
                v.get("pattern")
                    .and_then(|p| p.as_str())
                    .map(str::to_string)
            })
    } else {
        crate::formats::yaml::parse(text).ok().and_then(|entries| {
            crate::formats::yaml::find(&entries, "pattern")
                .and_then(|e| e.node.scalar())
                .map(|s| s.trim().to_string())
        })
    };
    if !matches!(
        pattern.as_deref(),
        Some("checkerboard" | "aprilgrid" | "charuco")
    ) {
        return parse(path, text).map(Board::Circles);
    }
    let number = |key: &str| -> Result<f64, Error> {
        if json {
            let v: serde_json::Value = serde_json::from_str(text).expect("parsed above");
            v.get(key)
                .and_then(serde_json::Value::as_f64)
                .ok_or_else(|| bad(format!("missing number '{key}'")))
        } else {
            let entries = crate::formats::yaml::parse(text).expect("parsed above");
            let v = crate::formats::yaml::find(&entries, key)
                .and_then(|e| e.node.scalar())
                .map(str::trim)
                .ok_or_else(|| bad(format!("missing key '{key}'")))?;
            crate::formats::yaml::parse_number(v)
                .ok_or_else(|| bad(format!("{key}: '{v}' is not a number")))
        }
    };
    let count = |key: &str| -> Result<usize, Error> {
        let v = number(key)?;
        if v.fract() == 0.0 && (0.0..=1e6).contains(&v) {
            Ok(v as usize)
        } else {
            Err(bad(format!("{key}: {v} is not a whole number")))
        }
    };
    // Metres to mm, rounded to 1e-9 mm so that 0.0231 m reads back as 23.1 mm exactly.
    let mm = |m: f64| (m * 1e12).round() / 1e9;
    let margin = number("margin_m").unwrap_or(0.0);
    if pattern.as_deref() == Some("charuco") {
        let dictionary = if json {
            let v: serde_json::Value = serde_json::from_str(text).expect("parsed above");
            v.get("dictionary")
                .and_then(|d| d.as_str())
                .map(str::to_string)
        } else {
            let entries = crate::formats::yaml::parse(text).expect("parsed above");
            crate::formats::yaml::find(&entries, "dictionary")
                .and_then(|e| e.node.scalar())
                .map(|s| s.trim().to_string())
        }
        .ok_or_else(|| bad("missing text 'dictionary'".into()))?;
        let legacy = if json {
            let v: serde_json::Value = serde_json::from_str(text).expect("parsed above");
            v.get("legacy").and_then(|l| l.as_bool()).unwrap_or(false)
        } else {
            number("legacy").unwrap_or(0.0) != 0.0
        };
        let board = Charuco::new(
            count("squares_x")?,
            count("squares_y")?,
            mm(number("square_m")?),
            mm(number("marker_m")?),
            &dictionary,
            legacy,
            mm(margin),
        )
        .map_err(|e| bad(e.to_string()))?;
        return Ok(Board::Charuco(board));
    }
    if pattern.as_deref() == Some("aprilgrid") {
        let board = AprilGrid::new(
            count("tag_cols")?,
            count("tag_rows")?,
            mm(number("tag_size_m")?),
            number("tag_spacing")?,
            mm(margin),
        )
        .map_err(|e| bad(e.to_string()))?;
        return Ok(Board::AprilGrid(board));
    }
    Checkerboard::new(
        count("squares_x")?,
        count("squares_y")?,
        mm(number("square_m")?),
        mm(margin),
    )
    .map(Board::Checker)
    .map_err(|e| bad(e.to_string()))
}

/// Reads `board.json` or `board.yaml` (by content: JSON starts with `{`). The pattern is
/// rebuilt from cols, rows, spacing and diameter and checked against the file's object points
/// when it has them.
pub fn parse(path: &str, text: &str) -> Result<CircleBoard, Error> {
    let bad = |message: String| Error::invalid("board", format!("{path}: {message}"));
    let (cols, rows, spacing, diameter, margin, points) = if text.trim_start().starts_with('{') {
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            bad(format!(
                "not valid JSON (line {}, column {}): {e}",
                e.line(),
                e.column()
            ))
        })?;
        let number = |key: &str| -> Result<f64, Error> {
            v.get(key)
                .and_then(serde_json::Value::as_f64)
                .ok_or_else(|| bad(format!("missing number '{key}'")))
        };
        if let Some(p) = v.get("pattern").and_then(|p| p.as_str())
            && p != "asymmetric_circles"
        {
            return Err(bad(format!(
                "pattern '{p}' is not a circle board; allowed here: asymmetric_circles"
            )));
        }
        let points = v
            .get("object_points_m")
            .and_then(|p| p.as_array())
            .map(|a| {
                a.iter()
                    .flat_map(|p| p.as_array().cloned().unwrap_or_default())
                    .filter_map(|x| x.as_f64())
                    .collect::<Vec<f64>>()
            });
        (
            number("cols")?,
            number("rows")?,
            number("spacing_m")?,
            number("diameter_m")?,
            v.get("margin_m").and_then(|m| m.as_f64()).unwrap_or(0.0),
            points,
        )
    } else {
        // OpenCV FileStorage YAML (as we write it, or as cv2.FileStorage rewrites it).
        let entries = crate::formats::yaml::parse(text).map_err(|e| {
            bad(format!(
                "line {}, column {}: {}",
                e.line, e.column, e.reason
            ))
        })?;
        let scalar = |key: &str| {
            crate::formats::yaml::find(&entries, key)
                .and_then(|e| e.node.scalar())
                .map(str::trim)
        };
        let number = |key: &str| -> Result<f64, Error> {
            let v = scalar(key).ok_or_else(|| bad(format!("missing key '{key}'")))?;
            crate::formats::yaml::parse_number(v)
                .ok_or_else(|| bad(format!("{key}: '{v}' is not a number")))
        };
        if let Some(p) = scalar("pattern")
            && p != "asymmetric_circles"
        {
            return Err(bad(format!(
                "pattern '{p}' is not a circle board; allowed here: asymmetric_circles"
            )));
        }
        let margin = scalar("margin_m")
            .and_then(crate::formats::yaml::parse_number)
            .unwrap_or(0.0);
        let data = match crate::formats::yaml::find(&entries, "object_points") {
            None => None,
            Some(points) => {
                let items = points
                    .node
                    .get("data")
                    .and_then(|d| d.node.items())
                    .ok_or_else(|| {
                        bad("object_points: expected an opencv-matrix with data: [ … ]".into())
                    })?;
                Some(
                    items
                        .iter()
                        .map(|v| v.scalar().and_then(crate::formats::yaml::parse_number))
                        .collect::<Option<Vec<f64>>>()
                        .ok_or_else(|| {
                            bad("object_points: data has a value that is not a number".into())
                        })?,
                )
            }
        };
        (
            number("cols")?,
            number("rows")?,
            number("spacing_m")?,
            number("diameter_m")?,
            margin,
            data,
        )
    };
    let count = |key: &str, v: f64| -> Result<usize, Error> {
        if v.fract() == 0.0 && (0.0..=1e6).contains(&v) {
            Ok(v as usize)
        } else {
            Err(bad(format!("{key}: {v} is not a whole number")))
        }
    };
    let board = CircleBoard::new(
        count("cols", cols)?,
        count("rows", rows)?,
        spacing * 1000.0,
        diameter * 1000.0,
        margin * 1000.0,
        true,
    )
    .map_err(|e| bad(e.to_string()))?;
    if let Some(points) = points {
        let expected: Vec<f64> = board
            .object_points_m()
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .collect();
        if points.len() != expected.len()
            || points
                .iter()
                .zip(&expected)
                .any(|(a, b)| (a - b).abs() > 1e-6)
        {
            return Err(bad(
                "object points disagree with cols, rows and spacing (only OpenCV's asymmetric layout is supported)".into(),
            ));
        }
    }
    Ok(board)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_files_read_back() {
        let board = CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false).unwrap();
        for bytes in [to_json(&board), to_yaml(&board)] {
            let text = String::from_utf8(bytes).unwrap();
            assert_eq!(parse("b", &text).unwrap(), board);
        }
    }

    #[test]
    fn checkerboard_files_read_back() {
        let board = Checkerboard::new(10, 7, 23.1, 20.0).unwrap();
        for bytes in [checker_to_json(&board), checker_to_yaml(&board)] {
            let text = String::from_utf8(bytes).unwrap();
            assert_eq!(
                parse_board("b", &text).unwrap(),
                Board::Checker(board.clone())
            );
        }
        let grid = AprilGrid::new(6, 5, 88.0, 0.3, 20.0).unwrap();
        for bytes in [aprilgrid_to_json(&grid), aprilgrid_to_yaml(&grid)] {
            let text = String::from_utf8(bytes).unwrap();
            assert_eq!(
                parse_board("b", &text).unwrap(),
                Board::AprilGrid(grid.clone())
            );
        }
        for legacy in [false, true] {
            let charuco = Charuco::new(5, 6, 40.0, 20.0, "6x6_250", legacy, 10.0).unwrap();
            for bytes in [charuco_to_json(&charuco), charuco_to_yaml(&charuco)] {
                let text = String::from_utf8(bytes).unwrap();
                assert_eq!(
                    parse_board("b", &text).unwrap(),
                    Board::Charuco(charuco.clone())
                );
            }
        }
        let circles = CircleBoard::new(4, 11, 30.0, 12.0, 20.0, false).unwrap();
        let text = String::from_utf8(to_json(&circles)).unwrap();
        assert_eq!(parse_board("b", &text).unwrap(), Board::Circles(circles));
    }

    #[test]
    fn bad_files_name_what_is_wrong() {
        let e = parse("b.json", "{\"cols\": 4}").unwrap_err().to_string();
        assert!(e.starts_with("board: b.json: missing number 'rows'"), "{e}");
        let e = parse("b.yaml", "cols: 4\nrows: x\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("rows: 'x' is not a number"), "{e}");
        let e = parse("b.json", "{nope").unwrap_err().to_string();
        assert!(e.contains("not valid JSON"), "{e}");
    }
}
