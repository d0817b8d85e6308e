//! numpy in and out: vectors checked for length and finiteness, matrices row-major.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// `obj` (a float64 numpy vector, read in place, or any sequence of numbers) as `n` finite
/// numbers; the error names `name`, the length or the index and value.
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = match obj.extract::<PyReadonlyArray1<'_, f64>>() {
        Ok(a) => match a.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => a.as_array().to_vec(),
        },
        Err(_) => obj.extract::<Vec<f64>>().map_err(|_| {
            PyValueError::new_err(format!(
                "{name}: expected a sequence of {n} numbers ({what}), got {}",
                obj.get_type()
                    .name()
                    .map(|s| s.to_string())
                    .unwrap_or_default()
            ))
        })?,
    };
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name} has {} values: expected {n} ({what})",
            v.len()
        )));
    }
    if let Some((i, bad)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}[{i}] = {bad}: expected finite numbers"
        )));
    }
    Ok(v)
}

/// A `rows × cols` float64 array from a column-major nalgebra matrix.
pub fn matrix<'py>(
    py: Python<'py>,
    m: &nalgebra::DMatrix<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (rows, cols) = m.shape();
    let mut flat = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            flat.push(m[(r, c)]);
        }
    }
    PyArray1::from_vec(py, flat).reshape([rows, cols])
}
