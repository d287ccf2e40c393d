//! Reading numbers from Python: numpy arrays (fast path), lists and tuples, with errors that
//! name the argument.

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// Copies a 1-D sequence of `buf.len()` finite numbers named `name` into `buf`.
///
/// A contiguous `float64` numpy array is read without allocating; anything else is
/// converted with `Vec<f64>` extraction (lists, tuples, other numpy dtypes).
pub fn read_into(name: &str, obj: &Bound<'_, PyAny>, buf: &mut [f64]) -> PyResult<()> {
    if let Ok(arr) = obj.cast::<PyArray1<f64>>() {
        if arr.is_contiguous() {
            // SAFETY: the slice is read and copied right here, while this thread holds the
            // GIL (abi3 builds run only on GIL-enabled CPython), so no Python code can write
            // to or free the array meanwhile, and no Rust code holds a mutable view of it.
            // This skips numpy's borrow tracker, which costs more than the copy.
            #[allow(unsafe_code)]
            let s = unsafe { arr.as_slice() };
            if let Ok(s) = s {
                return copy_checked(name, s.iter().copied(), s.len(), buf);
            }
        }
        let ro = arr.readonly();
        let view = ro.as_array();
        return copy_checked(name, view.iter().copied(), view.len(), buf);
    }
    let v = extract_vec(name, obj)?;
    copy_checked(name, v.iter().copied(), v.len(), buf)
}

/// A 1-D sequence of finite numbers of any length.
pub fn read_vec(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let v = extract_vec(name, obj)?;
    check_finite(name, &v)?;
    Ok(v)
}

/// Whether `+inf` is a valid value (a limit that is switched off).
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Inf {
    /// `+inf` accepted (NaN and `-inf` still refused).
    Allowed,
    /// Only finite numbers.
    Refused,
}

/// A number or a sequence of `len` numbers (a scalar is broadcast).
pub fn read_broadcast(
    name: &str,
    obj: &Bound<'_, PyAny>,
    len: usize,
    inf: Inf,
) -> PyResult<Vec<f64>> {
    let v = if let Ok(x) = obj.extract::<f64>() {
        vec![x; len]
    } else {
        let v = extract_vec(name, obj)?;
        if v.len() != len {
            return Err(PyValueError::new_err(format!(
                "{name} has {} values, expected {len}",
                v.len()
            )));
        }
        v
    };
    for (i, x) in v.iter().enumerate() {
        let what = if len == 1 || obj.extract::<f64>().is_ok() {
            name.to_owned()
        } else {
            format!("{name}[{i}]")
        };
        scalar_ok(&what, *x, inf)?;
    }
    Ok(v)
}

/// A number.
pub fn read_scalar(name: &str, obj: &Bound<'_, PyAny>, inf: Inf) -> PyResult<f64> {
    let x: f64 = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{name} must be a number")))?;
    scalar_ok(name, x, inf)?;
    Ok(x)
}

fn scalar_ok(name: &str, x: f64, inf: Inf) -> PyResult<()> {
    if x.is_finite() || (inf == Inf::Allowed && x == f64::INFINITY) {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!("{name} is not finite ({x})")))
    }
}

fn extract_vec(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(arr) = obj.cast::<numpy::PyUntypedArray>()
        && arr.ndim() != 1
    {
        return Err(PyValueError::new_err(format!(
            "{name} must be 1-D, got an array of shape {:?}",
            arr.shape()
        )));
    }
    obj.extract::<Vec<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a 1-D sequence of numbers (numpy array, list or tuple)"
        ))
    })
}

fn check_finite(name: &str, v: &[f64]) -> PyResult<()> {
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}[{i}] is not finite ({x})"
        )));
    }
    Ok(())
}

fn copy_checked(
    name: &str,
    it: impl Iterator<Item = f64>,
    len: usize,
    buf: &mut [f64],
) -> PyResult<()> {
    if len != buf.len() {
        return Err(PyValueError::new_err(format!(
            "{name} has {len} values, expected {}",
            buf.len()
        )));
    }
    for (i, (b, x)) in buf.iter_mut().zip(it).enumerate() {
        if !x.is_finite() {
            return Err(PyValueError::new_err(format!(
                "{name}[{i}] is not finite ({x})"
            )));
        }
        *b = x;
    }
    Ok(())
}
