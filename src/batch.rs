//! Batch evaluation of states read from CSV: the `dynamics` and `impact` commands' contract.
//!
//! Input columns are found by header name (any order, extra columns ignored). A missing column,
//! a row with the wrong number of fields or a field that is not a finite number is reported
//! with the file and line number.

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

/// Column names `prefix1..prefix12`.
pub fn joint_columns(prefix: &str) -> Vec<String> {
    (1..=NJ).map(|j| format!("{prefix}{j}")).collect()
}

/// Reads the named columns of a CSV text: one `Vec<f64>` per data row, in `columns` order.
pub fn read_columns(text: &str, file: &str, columns: &[String]) -> Result<Vec<Vec<f64>>, CsvError> {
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
            row.push(v);
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(CsvError::Empty { file: file.into() });
    }
    Ok(rows)
}

fn block(row: &[f64], k: usize) -> [f64; NJ] {
    std::array::from_fn(|i| row[k * NJ + i])
}

fn format_rows(header: &[String], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(
            &r.iter()
                .map(|v| format!("{v:.17e}"))
                .collect::<Vec<_>>()
                .join(","),
        );
        s.push('\n');
    }
    s
}

/// `gaitlab dynamics`: columns `q1..q12,dq1..dq12,ddq1..ddq12` in; out
/// `tau1..tau12,fx,fy,fz,mx,my,mz,cop_y,cop_z` (stance reaction, R0 axes, moment about O0).
pub fn dynamics_csv(robot: &Robot, text: &str, file: &str) -> Result<String, CsvError> {
    let mut cols = joint_columns("q");
    cols.extend(joint_columns("dq"));
    cols.extend(joint_columns("ddq"));
    let rows = read_columns(text, file, &cols)?;
    let mut header = joint_columns("tau");
    header.extend(["fx", "fy", "fz", "mx", "my", "mz", "cop_y", "cop_z"].map(String::from));
    let out: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            let res = inverse_dynamics(robot, &block(r, 0), &block(r, 1), &block(r, 2));
            let (cy, cz) = res.reaction.cop();
            let mut o = res.tau.to_vec();
            o.extend(res.reaction.to_array());
            o.extend([cy, cz]);
            o
        })
        .collect();
    Ok(format_rows(&header, &out))
}

/// `gaitlab impact`: columns `q1..q12,dq1..dq12` in; out `dq1..dq12` (after impact, before
/// relabelling), `v0x..w0z` (former stance foot twist), `ix..jz` (ground impulse on the landing
/// foot, R0 axes, moment about O13), `energy_lost`.
pub fn impact_csv(robot: &Robot, text: &str, file: &str) -> Result<String, CsvError> {
    let mut cols = joint_columns("q");
    cols.extend(joint_columns("dq"));
    let rows = read_columns(text, file, &cols)?;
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
    for (n, r) in rows.iter().enumerate() {
        let imp = impact_map(robot, &block(r, 0), &block(r, 1)).map_err(|e| CsvError::Row {
            file: file.into(),
            line: n + 2,
            problem: e.to_string(),
        })?;
        let mut o = imp.dq_plus.to_vec();
        o.extend(imp.v0.iter());
        o.extend(imp.w0.iter());
        o.extend(imp.impulse.to_array());
        o.push(imp.energy_lost());
        out.push(o);
    }
    Ok(format_rows(&header, &out))
}
