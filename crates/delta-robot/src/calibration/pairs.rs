//! Measured pose / joint-angle pairs and their CSV file format.
//!
//! ```text
//! # comment lines start with '#'; blank lines are skipped
//! node,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg
//! R0,0,0,-276,-16.61,-16.61,-16.61
//! ```
//!
//! Read with the `csv` crate: fields may be quoted, blanks around them are
//! trimmed. The header names the columns (any order); `node` is optional,
//! the six numeric columns are required. The file speaks millimetres and degrees, as
//! its column names say; [`Sample`] holds SI (m, rad). Errors name the line
//! (1-based) and the column.

use std::path::Path;

use super::CalibrationError;
use crate::kinematics::{Joints, Point};

/// One measured pair: tool point and the three joint angles read there.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Label from the `node` column, or `line N` when there is none.
    pub label: String,
    /// Measured tool point (m).
    pub point: Point,
    /// Measured joint angles (rad), positive downward.
    pub joints: Joints,
}

/// The numeric columns, in the order they fill a [`Sample`].
const NUMERIC: [&str; 6] = [
    "x_mm",
    "y_mm",
    "z_mm",
    "theta1_deg",
    "theta2_deg",
    "theta3_deg",
];

fn csv_error(line: usize, column: &str, reason: impl Into<String>) -> CalibrationError {
    CalibrationError::Csv {
        line,
        column: fmu_model::elide(column).into_owned(),
        reason: reason.into(),
    }
}

/// Largest pairs file [`read_pairs`] reads, bytes (16 MiB, some 200 000
/// pairs; a calibration uses tens to thousands of measured poses).
pub const MAX_PAIRS_FILE_BYTES: u64 = 16 << 20;

/// Parse pairs from CSV text (format in the module docs).
pub fn parse_pairs(text: &str) -> Result<Vec<Sample>, CalibrationError> {
    let mut records = records(text);
    let (header_line, header) = records
        .next()
        .transpose()?
        .ok_or_else(|| csv_error(1, "header", "the file has no header line"))?;
    let names: Vec<&str> = header.iter().collect();
    let mut node_col = None;
    let mut numeric_col = [usize::MAX; 6];
    for (i, name) in names.iter().enumerate() {
        if *name == "node" {
            if node_col.replace(i).is_some() {
                return Err(csv_error(header_line, name, "column appears twice"));
            }
        } else if let Some(k) = NUMERIC.iter().position(|n| n == name) {
            if numeric_col[k] != usize::MAX {
                return Err(csv_error(header_line, name, "column appears twice"));
            }
            numeric_col[k] = i;
        } else {
            return Err(csv_error(
                header_line,
                name,
                format!(
                    "unknown column (expected node (optional), {})",
                    NUMERIC.join(", ")
                ),
            ));
        }
    }
    if let Some(k) = numeric_col.iter().position(|&c| c == usize::MAX) {
        return Err(csv_error(
            header_line,
            NUMERIC[k],
            "required column is missing",
        ));
    }
    let mut samples = Vec::new();
    for record in records {
        let (line, row) = record?;
        let fields: Vec<&str> = row.iter().collect();
        if fields.len() != names.len() {
            return Err(csv_error(
                line,
                "row",
                format!(
                    "has {} fields, the header has {}",
                    fields.len(),
                    names.len()
                ),
            ));
        }
        let mut v = [0.0; 6];
        for (k, &col) in numeric_col.iter().enumerate() {
            let text = fields[col];
            let x: f64 = text.parse().map_err(|_| {
                csv_error(
                    line,
                    NUMERIC[k],
                    format!("'{}' is not a number", fmu_model::elide(text)),
                )
            })?;
            if !x.is_finite() {
                return Err(csv_error(
                    line,
                    NUMERIC[k],
                    format!("'{}' is not finite", fmu_model::elide(text)),
                ));
            }
            v[k] = x;
        }
        let label = match node_col {
            Some(c) if !fields[c].is_empty() => fields[c].to_string(),
            _ => format!("line {line}"),
        };
        samples.push(Sample {
            label,
            point: Point::new(v[0], v[1], v[2]) / 1000.0,
            joints: Joints::new(v[3], v[4], v[5]).map(f64::to_radians),
        });
    }
    Ok(samples)
}

/// The records of `text` with their 1-based line numbers, read by the `csv`
/// crate: fields trimmed and unquoted, rows of any length (checked by the
/// caller), blank lines and lines starting with `#` skipped.
fn records(
    text: &str,
) -> impl Iterator<Item = Result<(usize, csv::StringRecord), CalibrationError>> + '_ {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes())
        .into_records()
        .filter_map(|record| {
            let line = |p: Option<&csv::Position>| p.map_or(0, |p| p.line() as usize);
            match record {
                Ok(r) if blank_or_comment(&r) => None,
                Ok(r) => Some(Ok((line(r.position()), r))),
                Err(e) => Some(Err(csv_error(line(e.position()), "row", e.to_string()))),
            }
        })
}

/// A line of blanks, or a comment after blanks (the reader skips only those
/// that start in the first column).
fn blank_or_comment(r: &csv::StringRecord) -> bool {
    let first = r.get(0).unwrap_or("");
    first.starts_with('#') || (r.len() == 1 && first.is_empty())
}

/// Read pairs from a CSV file (format in the module docs).
pub fn read_pairs(path: impl AsRef<Path>) -> Result<Vec<Sample>, CalibrationError> {
    let path = path.as_ref();
    let text = fmu_model::read_text_bounded(path, MAX_PAIRS_FILE_BYTES, "MAX_PAIRS_FILE_BYTES")
        .map_err(|e| CalibrationError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
    parse_pairs(&text).map_err(|e| match e {
        CalibrationError::Csv {
            line,
            column,
            reason,
        } => CalibrationError::Csv {
            line,
            column,
            reason: format!("{reason} (in {})", path.display()),
        },
        other => other,
    })
}

/// Write pairs as CSV in the format [`parse_pairs`] reads (mm, deg), e.g. to
/// ship synthetic data. Labels are quoted where CSV needs it (a comma, a
/// quote).
pub fn format_pairs(samples: &[Sample]) -> String {
    let ok = "writing CSV to memory cannot fail";
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(std::iter::once("node").chain(NUMERIC))
        .expect(ok);
    for s in samples {
        let p = s.point * 1000.0;
        let q = s.joints.map(f64::to_degrees);
        let numbers = [p.x, p.y, p.z, q[0], q[1], q[2]].map(|v| v.to_string());
        w.write_record(std::iter::once(s.label.as_str()).chain(numbers.iter().map(String::as_str)))
            .expect(ok);
    }
    String::from_utf8(w.into_inner().expect(ok))
        .expect("the CSV writer writes the UTF-8 it is given")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_with_and_without_node_and_in_any_order() {
        let s = parse_pairs("# c\n\nnode,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg\nR0,0,0,-276,-16.61,-16.61,-16.61\n").unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].label, "R0");
        assert!((s[0].point.z + 0.276).abs() < 1e-15);
        assert!((s[0].joints[1] - (-16.61f64).to_radians()).abs() < 1e-15);
        let s = parse_pairs("theta3_deg,theta2_deg,theta1_deg,z_mm,y_mm,x_mm\n3,2,1,-300,20,10\n")
            .unwrap();
        assert_eq!(s[0].label, "line 2");
        assert!((s[0].point - Point::new(0.01, 0.02, -0.3)).norm() < 1e-15);
        assert!((s[0].joints[0] - 1f64.to_radians()).abs() < 1e-15);
        let back = parse_pairs(&format_pairs(&s)).unwrap();
        assert!((back[0].joints - s[0].joints).norm() < 1e-15);
    }

    #[test]
    fn errors_name_line_and_column() {
        let head = "node,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg\n";
        let e = parse_pairs(&format!("{head}R0,0,0,-276,abc,1,1\n")).unwrap_err();
        assert!(
            matches!(&e, CalibrationError::Csv { line: 2, column, .. } if column == "theta1_deg"),
            "{e}"
        );
        assert!(
            e.to_string().contains("line 2") && e.to_string().contains("abc"),
            "{e}"
        );
        let e = parse_pairs(&format!("#x\n{head}R0,0,0\n")).unwrap_err();
        assert!(matches!(e, CalibrationError::Csv { line: 3, .. }), "{e}");
        let e = parse_pairs("node,x_mm,y_mm,z_mm,theta1_deg,theta2_deg\n").unwrap_err();
        assert!(e.to_string().contains("theta3_deg"), "{e}");
        let e =
            parse_pairs("node,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg,w\n").unwrap_err();
        assert!(e.to_string().contains("unknown column"), "{e}");
        let e = parse_pairs(&format!("{head}R0,0,0,inf,1,1,1\n")).unwrap_err();
        assert!(e.to_string().contains("z_mm"), "{e}");
        assert!(parse_pairs("# only comments\n").is_err());
    }

    /// Regression: a huge cell was echoed whole in the error message.
    #[test]
    fn errors_quote_a_bounded_prefix_of_huge_cells() {
        let head = "node,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg\n";
        let cell = "9".repeat(2_000_000) + "x";
        let e = parse_pairs(&format!("{head}R0,0,0,-276,{cell},1,1\n")).unwrap_err();
        let text = e.to_string();
        assert!(text.len() < 400, "{} bytes", text.len());
        assert!(text.contains("... (2000001 bytes in all)"), "{text}");
        let column = "c".repeat(1_000_000);
        let e = parse_pairs(&format!("node,x_mm,{column}\n")).unwrap_err();
        assert!(e.to_string().len() < 400, "{} bytes", e.to_string().len());
    }

    #[test]
    fn reads_quotes_blanks_comments_and_crlf_and_quotes_labels_it_writes() {
        let s = parse_pairs(
            "# c\r\n  \r\n\"node\", x_mm ,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg\r\n  # indented\r\n\"R0, start\",0,0,-276,1,2,3\r\n",
        )
        .unwrap();
        assert_eq!(s[0].label, "R0, start");
        assert!((s[0].joints[2] - 3f64.to_radians()).abs() < 1e-15);
        let text = format_pairs(&s);
        assert!(text.contains("\"R0, start\""), "{text}");
        assert_eq!(parse_pairs(&text).unwrap()[0].label, "R0, start");
        let e = parse_pairs(
            "#\n\nnode,x_mm,y_mm,z_mm,theta1_deg,theta2_deg,theta3_deg\n  \nR0,0,0,q,1,1,1\n",
        )
        .unwrap_err();
        assert!(
            matches!(&e, CalibrationError::Csv { line: 5, column, .. } if column == "z_mm"),
            "{e}"
        );
    }
}
