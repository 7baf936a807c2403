//! NumPy input: any array-like of float64-convertible numbers, checked for shape and finiteness
//! with messages naming the argument, the row and the column.

use crate::input_err;
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// A batch of rows of `k` numbers read from a 1-D (one row) or 2-D (N rows) array: the
/// caller's array itself when it is C-contiguous float64 (read in place, no copy), else one
/// converted copy.
pub struct Rows<'py> {
    array: PyReadonlyArrayDyn<'py, f64>,
    pub n: usize,
    /// Whether the input was one row (1-D): results are returned 1-D too.
    pub single: bool,
}

impl Rows<'_> {
    /// The numbers, row after row.
    pub fn data(&self) -> &[f64] {
        self.array
            .as_slice()
            .expect("a C-contiguous array (checked in `rows`)")
    }
}

/// Converts `obj` to a C-contiguous float64 array (no copy when it already is one).
pub fn as_f64<'py>(obj: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() {
            return Ok(a.readonly());
        }
    }
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("ascontiguousarray", (obj, "float64"))?;
    Ok(a.cast_into::<PyArrayDyn<f64>>()?.readonly())
}

/// Reads `obj` (named `name` in errors) as rows of `k` finite numbers.
pub fn rows<'py>(obj: &Bound<'py, PyAny>, name: &str, k: usize) -> PyResult<Rows<'py>> {
    let a = as_f64(obj).map_err(|e| input_err(format!("{name}: not an array of numbers ({e})")))?;
    let shape = a.shape().to_vec();
    let (n, single) = match shape.as_slice() {
        [m] if *m == k => (1, true),
        [n, m] if *m == k => (*n, false),
        _ => {
            return Err(input_err(format!(
                "{name}: expected shape ({k},) or (N, {k}), got {shape:?}"
            )))
        }
    };
    let data = a.as_slice()?;
    if let Some(i) = data.iter().position(|x| !x.is_finite()) {
        return Err(input_err(format!(
            "{name}: row {}, column {}: not a finite number ({})",
            i / k,
            i % k,
            data[i]
        )));
    }
    Ok(Rows {
        array: a,
        n,
        single,
    })
}

/// Checks that batches have the same number of rows.
pub fn same_rows(named: &[(&str, &Rows)]) -> PyResult<()> {
    let (n0, r0) = named[0];
    for (n, r) in &named[1..] {
        if r.n != r0.n || r.single != r0.single {
            return Err(input_err(format!(
                "{n}: {} rows, but {n0} has {}",
                r.n, r0.n
            )));
        }
    }
    Ok(())
}

/// A fixed-size row.
pub fn row<const K: usize>(data: &[f64], i: usize) -> [f64; K] {
    std::array::from_fn(|j| data[i * K + j])
}

/// A 1-D vector of exactly `k` numbers.
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, k: usize) -> PyResult<Vec<f64>> {
    let r = rows(obj, name, k)?;
    if !r.single {
        return Err(input_err(format!("{name}: expected shape ({k},)")));
    }
    Ok(r.data().to_vec())
}

/// A 1-D array of any length (finite numbers).
pub fn flat(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = as_f64(obj).map_err(|e| input_err(format!("{name}: not an array of numbers ({e})")))?;
    if a.ndim() > 1 {
        return Err(input_err(format!(
            "{name}: expected a number or a 1-D array, got shape {:?}",
            a.shape()
        )));
    }
    let v = a.as_slice()?.to_vec();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(input_err(format!(
            "{name}[{i}]: not a finite number ({})",
            v[i]
        )));
    }
    Ok(v)
}
