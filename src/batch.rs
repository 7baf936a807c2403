//! Batch evaluation of states read from CSV: the `dynamics` and `impact` commands' contract.
//!
//! Input columns are found by header name (any order, extra columns ignored). A missing column,
//! a column named twice, a row with the wrong number of fields, a field that is not a finite
//! number or lies outside its bound ([`bound`]) is reported with the file, the line number and
//! the column; a row whose result would not be finite is refused (nothing is written).

use crate::dynamics::{impact_map, inverse_dynamics};
use crate::model::{Robot, NJ};

#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: line 1: missing column {column} (need {need})")]
    MissingColumn {
        file: String,
        column: String,
        need: String,
    },
    #[error("{file}: line {line}: {problem}")]
    Row {
        file: String,
        line: usize,
        problem: String,
    },
    #[error("{file}: no data rows")]
    Empty { file: String },
}

/// Largest |joint angle| accepted (rad): 16 turns, room for unwrapped encoder angles.
pub const MAX_ANGLE: f64 = 100.0;
/// Largest |joint rate| accepted (rad/s).
pub const MAX_RATE: f64 = 1e3;
/// Largest |joint acceleration| accepted (rad/s²).
pub const MAX_ACCEL: f64 = 1e6;

/// The bound on a state column by its prefix (`q`, `dq`, `ddq`): values beyond it are not a
/// state of a walking robot, and would only give overflowing results.
pub fn bound(column: &str) -> f64 {
    if column.starts_with("ddq") {
        MAX_ACCEL
    } else if column.starts_with("dq") {
        MAX_RATE
    } else {
        MAX_ANGLE
    }
}

/// Column names `prefix1..prefix12`.
pub fn joint_columns(prefix: &str) -> Vec<String> {
    (1..=NJ).map(|j| format!("{prefix}{j}")).collect()
}

/// Reads the named columns of a CSV text: one `Vec<f64>` per data row, in `columns` order.
pub fn read_columns(text: &str, file: &str, columns: &[String]) -> Result<Vec<Vec<f64>>, CsvError> {
    Ok(read_rows(text, file, columns)?
        .into_iter()
        .map(|(_, r)| r)
        .collect())
}

/// [`read_columns`] with each row's line number.
fn read_rows(
    text: &str,
    file: &str,
    columns: &[String],
) -> Result<Vec<(usize, Vec<f64>)>, CsvError> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| CsvError::Row {
            file: file.into(),
            line: 1,
            problem: e.to_string(),
        })?
        .clone();
    for (i, h) in headers.iter().enumerate() {
        if let Some(j) = headers.iter().take(i).position(|g| g == h) {
            return Err(CsvError::Row {
                file: file.into(),
                line: 1,
                problem: format!(
                    "column `{h}` appears twice (fields {} and {})",
                    j + 1,
                    i + 1
                ),
            });
        }
    }
    let need = columns
        .first()
        .map(|f| format!("{f}..{}", columns.last().unwrap()))
        .unwrap_or_default();
    let idx: Vec<usize> = columns
        .iter()
        .map(|c| {
            headers
                .iter()
                .position(|h| h == c)
                .ok_or_else(|| CsvError::MissingColumn {
                    file: file.into(),
                    column: c.clone(),
                    need: need.clone(),
                })
        })
        .collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| CsvError::Row {
            file: file.into(),
            line: e.position().map(|p| p.line() as usize).unwrap_or(0),
            problem: e.to_string(),
        })?;
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        if rec.len() != headers.len() {
            return Err(CsvError::Row {
                file: file.into(),
                line,
                problem: format!(
                    "expected {} fields (as in the header), found {}",
                    headers.len(),
                    rec.len()
                ),
            });
        }
        let mut row = Vec::with_capacity(idx.len());
        for (c, &i) in idx.iter().enumerate() {
            let field = &rec[i];
            let v: f64 = field.parse().map_err(|_| CsvError::Row {
                file: file.into(),
                line,
                problem: format!("column {}: `{field}` is not a number", columns[c]),
            })?;
            if !v.is_finite() {
                return Err(CsvError::Row {
                    file: file.into(),
                    line,
                    problem: format!("column {}: `{field}` is not finite", columns[c]),
                });
            }
            let b = bound(&columns[c]);
            if v.abs() > b {
                return Err(CsvError::Row {
                    file: file.into(),
                    line,
                    problem: format!(
                        "column {}: `{field}` is out of range (|value| ≤ {b:e})",
                        columns[c]
                    ),
                });
            }
            row.push(v);
        }
        rows.push((line, row));
    }
    if rows.is_empty() {
        return Err(CsvError::Empty { file: file.into() });
    }
    Ok(rows)
}

fn block(row: &[f64], k: usize) -> [f64; NJ] {
    std::array::from_fn(|i| row[k * NJ + i])
}

/// Refuses a result row with a value that is not finite (line = the input row's line).
fn finite_row(file: &str, line: usize, header: &[String], row: &[f64]) -> Result<(), CsvError> {
    match row.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(CsvError::Row {
            file: file.into(),
            line,
            problem: format!(
                "the result is not finite (output column {}): the state is outside what the model can evaluate",
                header[i]
            ),
        }),
    }
}

/// `gaitlab dynamics`: columns `q1..q12,dq1..dq12,ddq1..ddq12` in; out
/// `tau1..tau12,fx,fy,fz,mx,my,mz,cop_y,cop_z` (stance reaction, R0 axes, moment about O0).
pub fn dynamics_csv(robot: &Robot, text: &str, file: &str) -> Result<String, CsvError> {
    let mut cols = joint_columns("q");
    cols.extend(joint_columns("dq"));
    cols.extend(joint_columns("ddq"));
    let rows = read_rows(text, file, &cols)?;
    let mut header = joint_columns("tau");
    header.extend(["fx", "fy", "fz", "mx", "my", "mz", "cop_y", "cop_z"].map(String::from));
    let mut out = Vec::with_capacity(rows.len());
    for (line, r) in rows {
        let res = inverse_dynamics(robot, &block(&r, 0), &block(&r, 1), &block(&r, 2));
        let (cy, cz) = res.reaction.cop();
        let mut o = res.tau.to_vec();
        o.extend(res.reaction.to_array());
        o.extend([cy, cz]);
        finite_row(file, line, &header, &o)?;
        out.push(o);
    }
    Ok(crate::io::float_csv(&header, &out))
}

/// `gaitlab impact`: columns `q1..q12,dq1..dq12` in; out `dq1..dq12` (after impact, before
/// relabelling), `v0x..w0z` (former stance foot twist), `ix..jz` (ground impulse on the landing
/// foot, R0 axes, moment about O13), `energy_lost`.
pub fn impact_csv(robot: &Robot, text: &str, file: &str) -> Result<String, CsvError> {
    let mut cols = joint_columns("q");
    cols.extend(joint_columns("dq"));
    let rows = read_rows(text, file, &cols)?;
    let mut header = joint_columns("dq");
    header.extend(
        [
            "v0x",
            "v0y",
            "v0z",
            "w0x",
            "w0y",
            "w0z",
            "ix",
            "iy",
            "iz",
            "jx",
            "jy",
            "jz",
            "energy_lost",
        ]
        .map(String::from),
    );
    let mut out = Vec::with_capacity(rows.len());
    for (line, r) in rows {
        let imp = impact_map(robot, &block(&r, 0), &block(&r, 1)).map_err(|e| CsvError::Row {
            file: file.into(),
            line,
            problem: e.to_string(),
        })?;
        let mut o = imp.dq_plus.to_vec();
        o.extend(imp.v0.iter());
        o.extend(imp.w0.iter());
        o.extend(imp.impulse.to_array());
        o.push(imp.energy_lost());
        finite_row(file, line, &header, &o)?;
        out.push(o);
    }
    Ok(crate::io::float_csv(&header, &out))
}
