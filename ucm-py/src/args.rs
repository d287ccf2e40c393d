//! Reading numbers from Python: numpy arrays (fast path), lists and tuples, with errors that
//! name the argument.

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// The data pointer and length of `obj` if it is a 1-D, C-contiguous, aligned, native-endian
/// float64 numpy array (the arrays a control loop passes), and writeable if `writeable`:
/// the fast path of [`read_into`] and of `Controller.step`'s `out`. `None` for anything
/// else, which then takes the general path (or is refused).
///
/// Reads the array's header fields directly (numpy's C layout, the same on numpy 1 and 2
/// for these fields) instead of `cast::<PyArray1<f64>>()`, which also compares dtypes through
/// numpy's API and counts references.
pub fn f64_array(obj: &Bound<'_, PyAny>, writeable: bool) -> Option<(*mut f64, usize)> {
    use numpy::npyffi::{
        self, NPY_ARRAY_ALIGNED, NPY_ARRAY_C_CONTIGUOUS, NPY_ARRAY_WRITEABLE, NPY_TYPES,
    };
    use std::ffi::{c_char, c_int};
    let p = obj.as_ptr();
    // SAFETY: the caller holds the GIL (`Bound`). `PyArray_Check` tells whether `p` is a
    // numpy array; only then are its header fields read, through numpy's own struct
    // definitions (`_PyArray_GET_ITEM_DATA`), and the descriptor a live array always has.
    #[allow(unsafe_code)]
    unsafe {
        if npyffi::PyArray_Check(obj.py(), p) == 0 {
            return None;
        }
        let a = &*npyffi::_PyArray_GET_ITEM_DATA(p as *const npyffi::PyArrayObject);
        let mut need = NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED;
        if writeable {
            need |= NPY_ARRAY_WRITEABLE;
        }
        if a.nd != 1 || a.flags & need != need || a.descr.is_null() {
            return None;
        }
        let d = &(*a.descr).fields;
        let native = d.byteorder == b'=' as c_char
            || (cfg!(target_endian = "little") && d.byteorder == b'<' as c_char)
            || (cfg!(target_endian = "big") && d.byteorder == b'>' as c_char);
        if d.type_num != NPY_TYPES::NPY_DOUBLE as c_int || !native {
            return None;
        }
        let len = usize::try_from(*a.dimensions).ok()?;
        Some((a.data as *mut f64, len))
    }
}

/// The values of a float64 vector `obj` ([`f64_array`]), read in place.
fn f64_vector<'a>(obj: &'a Bound<'_, PyAny>) -> Option<&'a [f64]> {
    let (data, len) = f64_array(obj, false)?;
    if len == 0 {
        return Some(&[]);
    }
    // SAFETY: `f64_array` checked that `data` is the buffer of an aligned, C-contiguous 1-D
    // float64 array of `len` elements. The slice borrows `obj` (which keeps the array alive)
    // and is read while the GIL is held (abi3: GIL-enabled CPython only), so no Python code
    // can resize, free or write it meanwhile; numpy's borrow tracker is skipped (a read,
    // copied at once into the controller's buffer).
    #[allow(unsafe_code)]
    Some(unsafe { std::slice::from_raw_parts(data, len) })
}

/// Writes `values` into `obj` if it is a writeable float64 vector of the same length
/// ([`f64_array`]); `false` (nothing written) otherwise.
pub fn write_f64_vector(obj: &Bound<'_, PyAny>, values: &[f64]) -> bool {
    match f64_array(obj, true) {
        Some((data, len)) if len == values.len() => {
            if len > 0 {
                // SAFETY: `data` is the buffer of an aligned, C-contiguous, writeable 1-D
                // float64 array of `len` elements (`f64_array`), alive while `obj` is; the GIL
                // is held, so nothing else reads or writes it during the copy, and no Rust
                // reference to it outlives this block.
                #[allow(unsafe_code)]
                unsafe {
                    std::ptr::copy_nonoverlapping(values.as_ptr(), data, len)
                };
            }
            true
        }
        _ => false,
    }
}

/// Copies a 1-D sequence of `buf.len()` finite numbers named `name` into `buf`.
///
/// A contiguous `float64` numpy array is read without allocating ([`f64_vector`]); anything
/// else is converted with `Vec<f64>` extraction (lists, tuples, other numpy dtypes).
pub fn read_into(name: &str, obj: &Bound<'_, PyAny>, buf: &mut [f64]) -> PyResult<()> {
    if let Some(s) = f64_vector(obj) {
        return copy_checked(name, s.iter().copied(), s.len(), buf);
    }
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
