//! Input signals from a CSV table.
//!
//! Format: comma-separated (read with the `csv` crate: fields may be quoted,
//! blanks around them are trimmed), a header line, then one row per time
//! point. Blank lines and lines starting with `#` are skipped. The first
//! column must be `time` (s, finite, non-decreasing; a repeated time is a
//! discontinuity); every other column names an *input* variable of the FMU
//! (a name that is not an input is an error). Inputs without a column keep
//! their start values. Values: Reals are finite numbers, Integers whole
//! numbers, Booleans `0`/`1`/`true`/`false`; String inputs are not supported.
//!
//! Evaluation at time `t` (the same rules as fmpy's `Input`, so that both
//! masters feed identical values):
//! - before the first row / after the last: hold the first / last value;
//! - continuous Reals: linear interpolation between the bracketing rows
//!   `t0 <= t <= t1`: `w0 = (t1 - t) / (t1 - t0)`, `v = w0 v0 + (1 - w0) v1`;
//!   at a repeated time the value *after* the discontinuity is taken;
//! - Integers, Booleans and discrete Reals: sample-and-hold, the value of the
//!   last row with `time <= t`.
//!
//! Input events (see [`InputTable::events`]) are where a held value changes
//! or a time repeats; the simulation loop ends a step there when the FMU
//! accepts variable communication steps, as fmpy does.
//!
//! Times are compared with `isclose(a, b) = |a - b| <= 1e-9 max(|a|, |b|)`.
//! Every error names the file line and column (both 1-based).

use std::path::Path;

use fmu_model::elide;

use super::description::{Causality, ModelDescription, Variability, VariableKind};
use super::error::MasterError;
use super::instance::Instance;

/// A bad input table.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A problem at a position in the file.
    #[error("input CSV line {line}, column {column}: {reason}")]
    At {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        reason: String,
    },
    /// No header or no data rows.
    #[error("input CSV: {0}")]
    Empty(&'static str),
    /// The file could not be read.
    #[error("cannot read input CSV {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// How a column is fed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// Real, linearly interpolated.
    ContinuousReal,
    /// Real with discrete variability, held.
    DiscreteReal,
    /// Integer (or Enumeration), held.
    Integer,
    /// Boolean, held.
    Boolean,
}

/// One input signal.
#[derive(Debug, Clone, PartialEq)]
pub struct InputColumn {
    /// Variable name.
    pub name: String,
    /// Its value reference.
    pub value_reference: u32,
    /// Interpolation / type.
    pub kind: ColumnKind,
    /// One value per row (Integers and Booleans stored exactly as f64).
    pub values: Vec<f64>,
}

/// A parsed input table.
#[derive(Debug, Clone, PartialEq)]
pub struct InputTable {
    times: Vec<f64>,
    columns: Vec<InputColumn>,
}

/// `math.isclose` with its default relative tolerance.
pub fn isclose(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// Largest input CSV [`InputTable::from_file`] reads, bytes (256 MiB). The
/// table is held parsed (8 bytes per cell, a cell takes 2 or more bytes of
/// text), so this bounds its memory to about 1 GiB; an input table of a
/// simulation is typically kilobytes.
pub const MAX_INPUT_TABLE_BYTES: u64 = 256 << 20;

impl InputTable {
    /// Read and parse a CSV file against `md`'s inputs (at most
    /// [`MAX_INPUT_TABLE_BYTES`]).
    pub fn from_file(path: impl AsRef<Path>, md: &ModelDescription) -> Result<Self, InputError> {
        let path = path.as_ref();
        let text =
            fmu_model::read_text_bounded(path, MAX_INPUT_TABLE_BYTES, "MAX_INPUT_TABLE_BYTES")
                .map_err(|source| InputError::Io {
                    path: path.display().to_string(),
                    source,
                })?;
        Self::parse(&text, md)
    }

    /// Parse CSV text against `md`'s inputs.
    pub fn parse(text: &str, md: &ModelDescription) -> Result<Self, InputError> {
        let mut records = records(text);
        let (header_line, header) = records
            .next()
            .transpose()?
            .ok_or(InputError::Empty("no header line"))?;
        let names: Vec<String> = header.iter().map(str::to_string).collect();
        let at = |line, column, reason: String| InputError::At {
            line,
            column,
            reason,
        };
        if names[0] != "time" {
            return Err(at(
                header_line,
                1,
                format!(
                    "the first column must be `time`, found {:?}",
                    elide(&names[0])
                ),
            ));
        }
        let mut columns = Vec::with_capacity(names.len() - 1);
        for (j, name) in names.iter().enumerate().skip(1) {
            if name.is_empty() {
                return Err(at(header_line, j + 1, "empty column name".into()));
            }
            if names[..j].contains(name) {
                return Err(at(
                    header_line,
                    j + 1,
                    format!("column {:?} appears twice", elide(name)),
                ));
            }
            let Some(v) = md.variable(name) else {
                return Err(at(
                    header_line,
                    j + 1,
                    format!(
                        "unknown column {:?}: the FMU has no such variable (inputs: {})",
                        elide(name),
                        input_names(md)
                    ),
                ));
            };
            if v.causality != Causality::Input {
                return Err(at(
                    header_line,
                    j + 1,
                    format!(
                        "column {name:?} is not an input variable (inputs: {})",
                        input_names(md)
                    ),
                ));
            }
            let kind = match v.kind {
                VariableKind::Real { .. } if v.variability == Variability::Discrete => {
                    ColumnKind::DiscreteReal
                }
                VariableKind::Real { .. } => ColumnKind::ContinuousReal,
                VariableKind::Integer { .. } | VariableKind::Enumeration { .. } => {
                    ColumnKind::Integer
                }
                VariableKind::Boolean { .. } => ColumnKind::Boolean,
                VariableKind::String { .. } => {
                    return Err(at(
                        header_line,
                        j + 1,
                        format!("input {name:?} is a String; String inputs are not supported"),
                    ))
                }
            };
            columns.push(InputColumn {
                name: name.clone(),
                value_reference: v.value_reference,
                kind,
                values: Vec::new(),
            });
        }
        let mut times: Vec<f64> = Vec::new();
        for record in records {
            let (line, row) = record?;
            let fields: Vec<&str> = row.iter().collect();
            if fields.len() < names.len() {
                return Err(at(
                    line,
                    fields.len() + 1,
                    format!(
                        "missing value for column {:?} (expected {} columns, found {})",
                        names[fields.len()],
                        names.len(),
                        fields.len()
                    ),
                ));
            }
            if fields.len() > names.len() {
                return Err(at(
                    line,
                    names.len() + 1,
                    format!(
                        "extra value {:?}: the header has {} columns",
                        elide(fields[names.len()]),
                        names.len()
                    ),
                ));
            }
            let t: f64 = fields[0]
                .parse()
                .ok()
                .filter(|t: &f64| t.is_finite())
                .ok_or_else(|| {
                    at(
                        line,
                        1,
                        format!("bad time {:?}: not a finite number", elide(fields[0])),
                    )
                })?;
            if let Some(&prev) = times.last() {
                if t < prev {
                    return Err(at(
                        line,
                        1,
                        format!("time {t} is before the previous row's time {prev}: time must not decrease"),
                    ));
                }
            }
            times.push(t);
            for (j, column) in columns.iter_mut().enumerate() {
                let text = fields[j + 1];
                let value = parse_cell(column.kind, text).ok_or_else(|| {
                    at(
                        line,
                        j + 2,
                        format!(
                            "bad value {:?} for {:?}: expected {}",
                            elide(text),
                            column.name,
                            match column.kind {
                                ColumnKind::ContinuousReal | ColumnKind::DiscreteReal =>
                                    "a finite number",
                                ColumnKind::Integer => "a 32-bit integer",
                                ColumnKind::Boolean => "0, 1, true or false",
                            }
                        ),
                    )
                })?;
                column.values.push(value);
            }
        }
        if times.is_empty() {
            return Err(InputError::Empty("no data rows after the header"));
        }
        Ok(Self { times, columns })
    }

    /// The time column.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The input columns.
    pub fn columns(&self) -> &[InputColumn] {
        &self.columns
    }

    /// Input event times, sorted: every time that appears twice in a row
    /// (a discontinuity) and every row time at which a held (Integer,
    /// Boolean, discrete Real) column changes value.
    pub fn events(&self) -> Vec<f64> {
        let ts = &self.times;
        let mut events: Vec<f64> = Vec::new();
        for i in 1..ts.len() {
            if ts[i] == ts[i - 1] {
                events.push(ts[i]);
            }
            for c in &self.columns {
                if c.kind != ColumnKind::ContinuousReal && c.values[i] != c.values[i - 1] {
                    events.push(ts[i]);
                }
            }
        }
        events.sort_by(f64::total_cmp);
        events.dedup();
        events
    }

    /// The first event strictly after `t` (not `isclose` to it), or +inf.
    pub fn next_event(&self, t: f64) -> f64 {
        self.events()
            .into_iter()
            .find(|&e| e > t && !isclose(e, t))
            .unwrap_or(f64::INFINITY)
    }

    /// The value of every column at `t` (see the module docs).
    pub fn values_at(&self, t: f64) -> Vec<f64> {
        self.columns.iter().map(|c| self.value_at(c, t)).collect()
    }

    fn value_at(&self, column: &InputColumn, t: f64) -> f64 {
        let ts = &self.times;
        let vs = &column.values;
        let n = ts.len();
        if n < 2 {
            return vs[0];
        }
        // First index with ts[i0] >= t (numpy searchsorted, side left).
        let i0 = ts.partition_point(|&x| x < t);
        if i0 == 0 {
            return vs[0];
        }
        if i0 == n {
            return vs[n - 1];
        }
        match column.kind {
            ColumnKind::ContinuousReal => {
                if isclose(t, ts[i0]) && i0 < n - 1 && isclose(ts[i0], ts[i0 + 1]) {
                    let mut i = i0;
                    while i < n - 1 && isclose(ts[i], ts[i + 1]) {
                        i += 1;
                    }
                    return vs[i];
                }
                let (t0, t1) = (ts[i0 - 1], ts[i0]);
                let w0 = (t1 - t) / (t1 - t0);
                let w1 = 1.0 - w0;
                w0 * vs[i0 - 1] + w1 * vs[i0]
            }
            _ => {
                let mut i = i0 - 1;
                while i + 1 < n && (ts[i + 1] < t || isclose(t, ts[i + 1])) {
                    i += 1;
                }
                vs[i]
            }
        }
    }

    /// The first derivatives that carry the continuous Real columns through the
    /// step `[t, t + h]`: the chord `(v(t + h) - v(t)) / h` of the linear
    /// interpolant, i.e. the exact rate inside a table interval (Simulink's
    /// From Workspace feed). `(value references, slopes)`; empty without
    /// continuous Real columns.
    pub fn slopes(&self, t: f64, h: f64) -> (Vec<u32>, Vec<f64>) {
        self.columns
            .iter()
            .filter(|c| c.kind == ColumnKind::ContinuousReal)
            .map(|c| {
                let now = self.value_at(c, t);
                let next = self.value_at(c, t + h);
                (c.value_reference, (next - now) / h)
            })
            .unzip()
    }

    /// Set every input column to its value at `t` and, with `derivatives`, the
    /// continuous Real columns' first derivatives over the step of size `h`
    /// ([`Self::slopes`]) with `fmi2SetRealInputDerivatives`, so that an FMU
    /// that interpolates its inputs follows the table's ramps through the step
    /// instead of holding the value.
    pub fn apply_step(
        &self,
        instance: &mut Instance<'_>,
        t: f64,
        h: f64,
        derivatives: bool,
    ) -> Result<(), MasterError> {
        self.apply(instance, t)?;
        if derivatives {
            let (vrs, slopes) = self.slopes(t, h);
            if !vrs.is_empty() {
                instance.set_real_input_derivatives(&vrs, &vec![1; vrs.len()], &slopes)?;
            }
        }
        Ok(())
    }

    /// Set every input column of `instance` to its value at `t`.
    pub fn apply(&self, instance: &mut Instance<'_>, t: f64) -> Result<(), MasterError> {
        let values = self.values_at(t);
        let mut real = (Vec::new(), Vec::new());
        let mut int = (Vec::new(), Vec::new());
        let mut boolean = (Vec::new(), Vec::new());
        for (c, v) in self.columns.iter().zip(values) {
            match c.kind {
                ColumnKind::ContinuousReal | ColumnKind::DiscreteReal => {
                    real.0.push(c.value_reference);
                    real.1.push(v);
                }
                // Exact: Integer cells were parsed as i32 and stored as f64.
                ColumnKind::Integer => {
                    int.0.push(c.value_reference);
                    int.1.push(v as i32);
                }
                ColumnKind::Boolean => {
                    boolean.0.push(c.value_reference);
                    boolean.1.push(v != 0.0);
                }
            }
        }
        if !real.0.is_empty() {
            instance.set_real(&real.0, &real.1)?;
        }
        if !int.0.is_empty() {
            instance.set_integer(&int.0, &int.1)?;
        }
        if !boolean.0.is_empty() {
            instance.set_boolean(&boolean.0, &boolean.1)?;
        }
        Ok(())
    }
}

/// The records of `text` with their 1-based line numbers, read by the `csv`
/// crate: fields trimmed and unquoted, rows of any length (checked by the
/// caller), blank lines and lines starting with `#` skipped.
fn records(
    text: &str,
) -> impl Iterator<Item = Result<(usize, csv::StringRecord), InputError>> + '_ {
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
                Err(e) => Some(Err(InputError::At {
                    line: line(e.position()),
                    column: 1,
                    reason: e.to_string(),
                })),
            }
        })
}

/// A line of blanks, or a comment after blanks (the reader skips only those
/// that start in the first column).
fn blank_or_comment(r: &csv::StringRecord) -> bool {
    let first = r.get(0).unwrap_or("");
    first.starts_with('#') || (r.len() == 1 && first.is_empty())
}

fn parse_cell(kind: ColumnKind, text: &str) -> Option<f64> {
    match kind {
        ColumnKind::ContinuousReal | ColumnKind::DiscreteReal => {
            text.parse::<f64>().ok().filter(|v| v.is_finite())
        }
        ColumnKind::Integer => text.parse::<i32>().ok().map(f64::from),
        ColumnKind::Boolean => match text {
            "1" | "true" | "True" => Some(1.0),
            "0" | "false" | "False" => Some(0.0),
            _ => None,
        },
    }
}

fn input_names(md: &ModelDescription) -> String {
    let names: Vec<&str> = md
        .with_causality(Causality::Input)
        .map(|v| v.name.as_str())
        .collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn md() -> ModelDescription {
        ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="1" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="3" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="4" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#,
        )
        .unwrap()
    }

    fn err(text: &str) -> (usize, usize, String) {
        match InputTable::parse(text, &md()).unwrap_err() {
            InputError::At {
                line,
                column,
                reason,
            } => (line, column, reason),
            other => panic!("{other}"),
        }
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;

        fn cell() -> impl Strategy<Value = String> {
            prop_oneof![
                Just("time".to_string()),
                Just("u".to_string()),
                Just("k".to_string()),
                Just("b".to_string()),
                Just("y".to_string()),
                "-?[0-9]{1,4}(\\.[0-9]{0,3})?(e[+-]?[0-9]{1,3})?",
                Just("nan".to_string()),
                Just("1e999".to_string()),
                "\"[^\"]{0,20}\"",
                "\\PC{0,300}",
            ]
        }

        proptest! {
            #![proptest_config(ProptestConfig {
                cases: 256,
                failure_persistence: None,
                ..ProptestConfig::default()
            })]

            /// No text makes the parser panic; every error is one line of bounded length.
            #[test]
            fn the_parser_never_panics_and_errors_are_bounded(
                rows in prop::collection::vec(prop::collection::vec(cell(), 0..6), 0..6)
            ) {
                let text: String = rows.iter().map(|r| r.join(",") + "\n").collect();
                if let Err(e) = InputTable::parse(&text, &md()) {
                    let e = e.to_string();
                    prop_assert!(e.chars().count() <= 600, "{} chars: {e}", e.len());
                    prop_assert!(!e.contains('\n'), "not one line: {e}");
                }
            }

            /// A valid table (increasing times, finite values) reads back exactly.
            #[test]
            fn valid_tables_round_trip(
                rows in prop::collection::vec((0.001f64..10.0, -1e6f64..1e6, -1000i32..1000, any::<bool>()), 1..20)
            ) {
                let mut t = 0.0;
                let mut text = "time,u,k,b\n".to_string();
                let mut times = Vec::new();
                for (dt, u, k, b) in &rows {
                    t += dt;
                    times.push(t);
                    text.push_str(&format!("{t},{u},{k},{}\n", u8::from(*b)));
                }
                let table = InputTable::parse(&text, &md()).unwrap();
                prop_assert_eq!(table.times(), &times[..]);
                for (i, (_, u, k, b)) in rows.iter().enumerate() {
                    prop_assert_eq!(table.values_at(times[i]), vec![*u, f64::from(*k), f64::from(u8::from(*b))]);
                }
            }
        }
    }

    #[test]
    fn interpolates_reals_and_holds_discrete_values() {
        let t = InputTable::parse("time,u,k,b\n0,0,1,0\n1,10,2,1\n2,20,3,0\n", &md()).unwrap();
        assert_eq!(t.values_at(-1.0), vec![0.0, 1.0, 0.0]);
        assert_eq!(t.values_at(0.25), vec![2.5, 1.0, 0.0]);
        assert_eq!(t.values_at(1.0), vec![10.0, 2.0, 1.0]);
        assert_eq!(t.values_at(1.5), vec![15.0, 2.0, 1.0]);
        assert_eq!(t.values_at(5.0), vec![20.0, 3.0, 0.0]);
    }

    #[test]
    fn events_are_repeated_times_and_changes_of_held_values() {
        let t = InputTable::parse(
            "time,u,k,b\n0,0,1,0\n0.5,3,1,0\n0.5,4,1,0\n0.7,5,2,0\n0.9,6,2,1\n1.2,7,2,1\n",
            &md(),
        )
        .unwrap();
        assert_eq!(t.events(), vec![0.5, 0.7, 0.9]);
        assert_eq!(t.next_event(0.0), 0.5);
        assert_eq!(t.next_event(0.5), 0.7);
        assert_eq!(t.next_event(0.7 - 1e-12), 0.9);
        assert_eq!(t.next_event(0.95), f64::INFINITY);
    }

    #[test]
    fn a_repeated_time_is_a_step_taken_on_its_right_side() {
        let t = InputTable::parse("time,u\n0,0\n1,0\n1,5\n2,5\n", &md()).unwrap();
        assert_eq!(t.values_at(0.5), vec![0.0]);
        assert_eq!(t.values_at(1.0), vec![5.0]);
        assert_eq!(t.values_at(1.5), vec![5.0]);
    }

    #[test]
    fn errors_name_line_and_column() {
        let (l, c, r) = err("time,u,zz\n0,1,2\n");
        assert_eq!((l, c), (1, 3), "{r}");
        assert!(r.contains("zz") && r.contains("u, k, b"), "{r}");
        let (l, c, r) = err("time,y\n0,1\n");
        assert_eq!((l, c), (1, 2), "{r}");
        let (l, c, _) = err("u,time\n0,1\n");
        assert_eq!((l, c), (1, 1));
        let (l, c, r) = err("# comment\ntime,u,k\n0,1,2\n1,1\n");
        assert_eq!((l, c), (4, 3), "{r}");
        assert!(r.contains("\"k\""), "{r}");
        let (l, c, _) = err("time,u\n0,1\n1,2,3\n");
        assert_eq!((l, c), (3, 3));
        let (l, c, r) = err("time,u\n0,1\n2,1\n1,1\n");
        assert_eq!((l, c), (4, 1), "{r}");
        let (l, c, r) = err("time,u,k\n0,1.5e,2\n");
        assert_eq!((l, c), (2, 2), "{r}");
        assert!(r.contains("1.5e"));
        let (l, c, _) = err("time,u,k\n0,1,2.5\n");
        assert_eq!((l, c), (2, 3));
        let (l, c, _) = err("time,b\n0,yes\n");
        assert_eq!((l, c), (2, 2));
        let (l, c, _) = err("time,u\nnan,1\n");
        assert_eq!((l, c), (2, 1));
        assert!(matches!(
            InputTable::parse("time,u\n", &md()),
            Err(InputError::Empty(_))
        ));
    }

    /// Regression: a 200 MB CSV cell gave a 209 MB error message.
    #[test]
    fn errors_quote_a_bounded_prefix_of_huge_cells() {
        let cell = "1".repeat(3_000_000) + "z";
        for text in [
            format!("time,u\n0,{cell}\n"),
            format!("time,u\n{cell},1\n"),
            format!("time,u\n0,1,{cell}\n"),
            format!("time,{cell}\n0,1\n"),
            format!("{cell},u\n0,1\n"),
        ] {
            let e = InputTable::parse(&text, &md()).unwrap_err().to_string();
            assert!(e.len() < 400, "{} bytes: {}", e.len(), &e[..200]);
            assert!(e.contains("... (3000001 bytes in all)"), "{e}");
        }
    }

    #[test]
    fn accepts_quotes_blanks_comments_and_crlf() {
        let t = InputTable::parse(
            "# c\r\n\r\n  \r\n\"time\",\"u\" ,k\r\n  # indented\r\n0,\"1.5\",2\r\n 1 , 2.5 , 3 \r\n",
            &md(),
        )
        .unwrap();
        assert_eq!(t.times(), [0.0, 1.0]);
        assert_eq!(t.values_at(1.0), vec![2.5, 3.0]);
        // Line numbers count the skipped lines.
        let (l, c, _) = err("# c\n\n  \ntime,u\n0,x\n");
        assert_eq!((l, c), (5, 2));
    }
}
