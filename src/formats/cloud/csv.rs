//! CSV point clouds: a header row naming the columns, then one point per row, comma-separated.
//!
//! Columns are found by name in any order (`x,y,z,intensity`, `intensity` also as `signal` or
//! `scalar_intensity`; optional `ring`, `reflectivity`), case-insensitive; other columns are
//! ignored. Values are decimal numbers (`nan` for a no-return point of an organised cloud);
//! ring and reflectivity integers 0–65535. A file without a header row (its first row all
//! numbers) is read by position: `x,y,z,intensity[,ring[,reflectivity]]`.
//!
//! Organised clouds: columns `row,column` give each point's place in the grid (rows of the
//! file row-major, so point k is at row k / W, column k mod W of a W × H grid); without them
//! the cloud is unorganised. We write the first line as the header row, so that any CSV reader
//! (pandas, `numpy.loadtxt(…, delimiter=",", skiprows=1)`, a spreadsheet) takes it as one.
//! Files of earlier versions stated the grid in a comment line `# width W height H` before the
//! header row; it is still read. Other lines starting with `#` are comments.
//!
//! Parsing uses the `csv` crate (quoting, CRLF, positions in errors).

use super::codec::{self, CloudFileError, Role, Slots, Values};
use super::{CloudError, PointCloud};

/// Reads a CSV cloud's bytes; `file` names it in errors. The cloud is checked with
/// [`PointCloud::validate`].
pub fn parse(file: &str, bytes: &[u8]) -> Result<PointCloud, CloudFileError> {
    // The grid comment, if any, among the comment lines before the header row.
    let mut grid = None;
    for (number, raw, _) in codec::lines_from(bytes, 0, 0) {
        let line = codec::text(file, number, raw)?.trim();
        let Some(comment) = line.strip_prefix('#') else {
            if line.is_empty() {
                continue;
            }
            break;
        };
        let tokens: Vec<&str> = comment.split_whitespace().collect();
        if let ["width", w, "height", h] = tokens.as_slice() {
            let parse = |t: &str, what: &str| {
                t.parse::<usize>().map_err(|_| {
                    CloudFileError::line(file, number, format!("grid comment {what} '{t}'; allowed: an integer ≥ 0 (# width W height H)"))
                })
            };
            grid = Some((parse(w, "width")?, parse(h, "height")?, number));
        }
    }
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(::csv::Trim::All)
        .from_reader(bytes);
    let position_of = |e: &::csv::Error| e.position().map(|p| p.line() as usize);
    let csv_error = |e: ::csv::Error| {
        let line = position_of(&e);
        let message = match e.kind() {
            ::csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => {
                format!(
                    "{len} columns but the header row has {expected_len}; allowed: one value per column"
                )
            }
            ::csv::ErrorKind::Utf8 { .. } => "the row is not UTF-8 text; allowed: text".to_string(),
            _ => format!("{e}; allowed: comma-separated values"),
        };
        match line {
            Some(l) => CloudFileError::line(file, l, message),
            None => CloudFileError::file(file, message),
        }
    };
    let mut record = ::csv::StringRecord::new();
    if !reader.read_record(&mut record).map_err(csv_error)? {
        return Err(CloudFileError::file(
            file,
            format!(
                "no header row; allowed: a first row naming the columns ({})",
                codec::NAMES
            ),
        ));
    }
    // A first row of numbers is data: the columns are then x, y, z, intensity, ring,
    // reflectivity by position.
    let headerless = record.iter().all(|t| t.parse::<f64>().is_ok());
    let headers = if headerless {
        if !(4..=6).contains(&record.len()) {
            return Err(CloudFileError::line(
                file,
                record.position().map_or(1, |p| p.line() as usize),
                format!(
                    "{} columns and no header row; allowed: a header row naming the columns ({}), or 4 to 6 columns x,y,z,intensity[,ring[,reflectivity]]",
                    record.len(),
                    codec::NAMES
                ),
            ));
        }
        ::csv::StringRecord::from(
            ["x", "y", "z", "intensity", "ring", "reflectivity"][..record.len()].to_vec(),
        )
    } else {
        record.clone()
    };
    let header_line = record.position().map_or(1, |p| p.line() as usize);
    if headers.is_empty() || headers.iter().all(str::is_empty) {
        return Err(CloudFileError::file(
            file,
            format!(
                "no header row; allowed: a first row naming the columns ({})",
                codec::NAMES
            ),
        ));
    }
    let mut slots = Slots::default();
    let (mut row_column, mut column_column) = (None, None);
    for (i, name) in headers.iter().enumerate() {
        if let Some(role) = Role::of(name) {
            slots
                .assign(role, i, name)
                .map_err(|m| CloudFileError::line(file, header_line.max(1), m))?;
        }
        match name.trim().to_ascii_lowercase().as_str() {
            "row" if row_column.is_none() => row_column = Some(i),
            "column" if column_column.is_none() => column_column = Some(i),
            _ => {}
        }
    }
    slots
        .require()
        .map_err(|m| CloudFileError::line(file, header_line.max(1), m))?;
    let grid_columns = match (row_column, column_column) {
        (Some(r), Some(c)) => Some((r, c)),
        (None, None) => None,
        _ => {
            return Err(CloudFileError::line(
                file,
                header_line.max(1),
                "a 'row' column without 'column' (or the reverse); allowed: both (an organised cloud) or neither".to_string(),
            ));
        }
    };
    let used: Vec<(usize, usize)> = (0..6).filter_map(|r| slots.0[r].map(|i| (r, i))).collect();
    let mut points = Vec::new();
    let mut places: Vec<(usize, usize, usize)> = Vec::new();
    let mut first = headerless;
    loop {
        if !first {
            match reader.read_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => return Err(csv_error(e)),
            }
        }
        first = false;
        let line = record.position().map_or(0, |p| p.line() as usize);
        if record.len() != headers.len() {
            return Err(CloudFileError::line(
                file,
                line,
                format!(
                    "{} columns but the header row has {}; allowed: one value per column",
                    record.len(),
                    headers.len()
                ),
            ));
        }
        let mut v: Values = [0.0; 6];
        for &(r, i) in &used {
            let t = record.get(i).unwrap_or("");
            // Coordinates and intensity parse as f32 directly (no double rounding).
            let value = if r < 4 {
                t.parse::<f32>().ok().map(f64::from)
            } else {
                t.parse::<f64>().ok()
            };
            v[r] = value.ok_or_else(|| {
                CloudFileError::line(file, line, format!("column '{}' value '{t}' is not a number; allowed: a decimal number (nan for no return)", &headers[i]))
            })?;
        }
        if let Some((r, c)) = grid_columns {
            let index = |i: usize| {
                let t = record.get(i).unwrap_or("");
                t.parse::<usize>().map_err(|_| {
                    CloudFileError::line(
                        file,
                        line,
                        format!(
                            "column '{}' value '{t}' is not a grid index; allowed: an integer ≥ 0",
                            &headers[i]
                        ),
                    )
                })
            };
            places.push((index(r)?, index(c)?, line));
        }
        points.push(codec::make_point(&v).map_err(|m| CloudFileError::line(file, line, m))?);
    }
    if let Some(&(_, _, first_line)) = places.first() {
        let width = places.iter().map(|p| p.1).max().unwrap_or(0) + 1;
        for (k, &(row, column, line)) in places.iter().enumerate() {
            if (row, column) != (k / width, k % width) {
                return Err(CloudFileError::line(
                    file,
                    line,
                    format!(
                        "row {row}, column {column} out of order; allowed: the grid row-major (this point is row {}, column {} of a grid {width} wide)",
                        k / width,
                        k % width
                    ),
                ));
            }
        }
        if points.len() % width != 0 {
            return Err(CloudFileError::line(
                file,
                first_line,
                format!(
                    "{} rows do not fill a grid {width} wide; allowed: width × height rows",
                    points.len()
                ),
            ));
        }
        if grid.is_none() {
            grid = Some((width, points.len() / width, first_line));
        }
    }
    let (width, height) = match grid {
        Some((w, h, line)) => {
            if w.checked_mul(h) != Some(points.len()) {
                return Err(CloudFileError::line(
                    file,
                    line,
                    format!(
                        "grid comment width {w} height {h} but {} rows; allowed: width × height = rows",
                        points.len()
                    ),
                ));
            }
            (w, h)
        }
        None => (points.len(), 1),
    };
    codec::finish(file, points, width, height, slots.fields())
}

/// The CSV bytes of `cloud` (checked with [`PointCloud::validate`] first): header row
/// `x,y,z,intensity[,ring][,reflectivity]` (and `,row,column` for an organised cloud) as the
/// first line, values that read back to the same `f32`, `\n` line ends. Deterministic.
pub fn to_bytes(cloud: &PointCloud) -> Result<Vec<u8>, CloudError> {
    cloud.validate()?;
    let organised = cloud.is_organised();
    let mut text = String::with_capacity(cloud.points.len() * 48 + 64);
    text.push_str("x,y,z,intensity");
    if cloud.fields.ring {
        text.push_str(",ring");
    }
    if cloud.fields.reflectivity {
        text.push_str(",reflectivity");
    }
    if organised {
        text.push_str(",row,column");
    }
    text.push('\n');
    let width = cloud.width.max(1);
    for (k, p) in cloud.points.iter().enumerate() {
        for (k, c) in p.position.iter().chain([&p.intensity]).enumerate() {
            if k > 0 {
                text.push(',');
            }
            codec::push_f32(&mut text, *c);
        }
        if cloud.fields.ring {
            text.push_str(&format!(",{}", p.ring));
        }
        if cloud.fields.reflectivity {
            text.push_str(&format!(",{}", p.reflectivity));
        }
        if organised {
            text.push_str(&format!(",{},{}", k / width, k % width));
        }
        text.push('\n');
    }
    Ok(text.into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::cloud::test_clouds;

    #[test]
    fn round_trips_are_bit_exact_for_both_shapes_and_field_sets() {
        for cloud in test_clouds() {
            let bytes = to_bytes(&cloud).unwrap();
            let back = parse("t.csv", &bytes).unwrap_or_else(|e| panic!("{e}"));
            crate::formats::cloud::assert_bit_equal(&cloud, &back, "csv");
            assert_eq!(bytes, to_bytes(&cloud).unwrap(), "deterministic");
        }
    }

    #[test]
    fn reads_any_column_order_extra_columns_aliases_quotes_and_crlf() {
        let text = "# exported\r\nid, Signal ,\"z\",y,x\r\n7,12,3,2,1\r\n8,0,-1,-2,-3.5\r\n";
        let c = parse("c.csv", text.as_bytes()).unwrap();
        assert_eq!(c.points[0].position, [1.0, 2.0, 3.0]);
        assert_eq!(c.points[0].intensity, 12.0);
        assert_eq!(c.points[1].position, [-3.5, -2.0, -1.0]);
        assert!(!c.is_organised());
    }

    #[test]
    fn the_first_line_is_the_header_and_old_commented_and_headerless_files_read() {
        for cloud in test_clouds() {
            let text = String::from_utf8(to_bytes(&cloud).unwrap()).unwrap();
            let first = text.lines().next().unwrap();
            assert!(first.starts_with("x,y,z,intensity"), "{first}");
            assert_eq!(first.ends_with(",row,column"), cloud.is_organised());
            // Headerless: the same rows without the header (and without the grid columns).
            let body: String = text
                .lines()
                .skip(1)
                .map(|l| {
                    let keep = if cloud.is_organised() {
                        l.split(',').count() - 2
                    } else {
                        99
                    };
                    l.split(',').take(keep).collect::<Vec<_>>().join(",") + "\n"
                })
                .collect();
            let back = parse("h.csv", body.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(back.points.len(), cloud.points.len());
            for (a, b) in back.points.iter().zip(&cloud.points) {
                assert_eq!(a.position.map(f32::to_bits), b.position.map(f32::to_bits));
            }
        }
        // The layout of earlier versions: the grid in a comment before the header row.
        let old = "# width 2 height 1\nx,y,z,intensity\n1,2,3,4\n5,6,7,8\n";
        let c = parse("old.csv", old.as_bytes()).unwrap();
        assert_eq!((c.width, c.height), (2, 1));
        let new = "x,y,z,intensity,row,column\n1,2,3,4,0,0\n5,6,7,8,0,1\n";
        let c = parse("new.csv", new.as_bytes()).unwrap();
        assert_eq!((c.width, c.height), (2, 1));
    }

    #[test]
    fn malformed_files_give_one_line_errors_naming_what_is_wrong() {
        let cases: &[(&str, &str)] = &[
            (
                "x,y,z,intensity\n1,2,3,4\n1,2,3\n",
                "c.csv: line 3: 3 columns but the header row has 4",
            ),
            (
                "x,y,z,intensity\n1,2,3,4\n1,2,zz,4\n",
                "c.csv: line 3: column 'z' value 'zz' is not a number",
            ),
            (
                "x,y,z\n1,2,3\n",
                "c.csv: line 1: no intensity field; allowed names",
            ),
            ("x,y,z,intensity\n", "c.csv: cloud: no points with a return"),
            ("", "c.csv: no header row"),
            (
                "x,y,z,intensity\n1,nan,3,4\n",
                "c.csv: cloud: point 0 has a non-finite y",
            ),
            (
                "# width 2 height 2\nx,y,z,intensity\n1,2,3,4\n",
                "c.csv: line 1: grid comment width 2 height 2 but 1 rows",
            ),
            (
                "x,y,z,intensity,ring\n1,2,3,4,-1\n",
                "c.csv: line 2: ring value -1 is not allowed; allowed: integers 0–65535",
            ),
            (
                "x,y,x,intensity\n",
                "c.csv: line 1: field 'x' is a second x field",
            ),
            ("1,2,3\n", "c.csv: line 1: 3 columns and no header row"),
            (
                "x,y,z,intensity,row,column\n1,2,3,4,0,1\n",
                "c.csv: line 2: row 0, column 1 out of order",
            ),
            (
                "x,y,z,intensity,row\n1,2,3,4,0\n",
                "c.csv: line 1: a 'row' column without 'column'",
            ),
        ];
        for (text, want) in cases {
            let got = parse("c.csv", text.as_bytes()).unwrap_err().to_string();
            assert!(got.starts_with(want), "got: {got}\nwant: {want}");
            assert!(!got.contains('\n'), "one line: {got}");
        }
    }
}
