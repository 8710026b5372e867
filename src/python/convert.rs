//! Python values to Rust numbers and back: real numbers, fixed-length vectors, integers,
//! scenario values (TOML), small numpy arrays. Every refusal names the argument.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::to_py;
use crate::error::Error;

pub(crate) fn fixed<const N: usize>(field: &str, v: Vec<f64>) -> PyResult<[f64; N]> {
    let got = v.len();
    v.try_into().map_err(|_| {
        to_py(Error::Length {
            field: field.into(),
            expected: N,
            got,
        })
    })
}

/// The name of a value's type, for messages ("str", "float64", ...).
pub(crate) fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default()
}

/// The numpy dtype kind of a numpy scalar or array ('b' bool, 'i'/'u' integer, 'f' float,
/// 'c' complex, ...); `None` for anything that is not numpy's.
pub(crate) fn numpy_kind(v: &Bound<'_, PyAny>) -> Option<String> {
    if v.is_instance_of::<pyo3::types::PyFloat>() || v.is_instance_of::<pyo3::types::PyInt>() {
        return None; // numpy's float64 is a Python float too; it is a real number either way
    }
    // anything whose dtype has no string `kind` (a torch tensor, say) is not numpy's
    v.getattr("dtype")
        .and_then(|dtype| dtype.getattr("kind"))
        .and_then(|kind| kind.extract::<String>())
        .ok()
}

/// Whether `v` is a numpy bool scalar.
pub(crate) fn is_numpy_bool(v: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(numpy_kind(v).as_deref() == Some("b") && v.getattr("ndim")?.extract::<usize>()? == 0)
}

/// The value of a real number: a Python int or float (not a bool) or a numpy integer or float
/// scalar; `None` for anything else (bools, strings, complex numbers of any imaginary part),
/// and for an int too large for a double.
pub(crate) fn real_number(v: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    use pyo3::types::{PyBool, PyFloat, PyInt};
    if v.is_instance_of::<PyBool>() {
        return Ok(None);
    }
    if v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyInt>() {
        return Ok(v.extract::<f64>().ok());
    }
    match numpy_kind(v).as_deref() {
        Some("i" | "u" | "f") if v.getattr("ndim")?.extract::<usize>()? == 0 => {
            Ok(v.extract::<f64>().ok())
        }
        _ => Ok(None),
    }
}

/// A 1-d sequence of real numbers (a list, a tuple, or a numpy array of a real dtype); anything
/// else is a TypeError naming the argument.
pub(crate) fn real_vec(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    use pyo3::exceptions::PyTypeError;
    let bad = |what: String| {
        PyTypeError::new_err(format!(
            "{name} must be a 1-d sequence of real numbers, got {what}"
        ))
    };
    if v.is_instance_of::<pyo3::types::PyString>() || v.is_instance_of::<pyo3::types::PyBytes>() {
        return Err(bad(type_name(v)));
    }
    if let (Some(kind), Ok(ndim)) = (numpy_kind(v), v.getattr("ndim")) {
        let ndim: usize = ndim.extract()?;
        if !matches!(kind.as_str(), "f" | "i" | "u") {
            return Err(bad(format!(
                "an array of dtype {}",
                v.getattr("dtype")?.str()?
            )));
        }
        if ndim != 1 {
            return Err(bad(format!("an array with {ndim} dimensions")));
        }
    }
    let mut out = Vec::new();
    for (i, item) in v.try_iter().map_err(|_| bad(type_name(v)))?.enumerate() {
        let item = item?;
        match real_number(&item)? {
            Some(x) => out.push(x),
            None => return Err(bad(format!("{} at index {i}", type_name(&item)))),
        }
    }
    Ok(out)
}

/// The integer a Python int or a numpy integer scalar holds, as a Python int; `None` for
/// anything else (bools, Python's or numpy's, included).
pub(crate) fn integer_of<'py>(v: &Bound<'py, PyAny>) -> Option<Bound<'py, PyAny>> {
    if v.is_instance_of::<pyo3::types::PyBool>() || v.is_instance_of::<pyo3::types::PyFloat>() {
        return None;
    }
    if v.is_instance_of::<pyo3::types::PyInt>() {
        return Some(v.clone());
    }
    match numpy_kind(v).as_deref() {
        Some("i" | "u") => v.call_method0("__index__").ok(),
        _ => None,
    }
}

/// A positive integer argument; anything else is a ValueError (or TypeError) naming it.
pub(crate) fn positive_int(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    let Some(i) = integer_of(v) else {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{name} must be an integer, got {}",
            type_name(v)
        )));
    };
    match i.extract::<i64>() {
        Ok(n) if n >= 1 => Ok(n as u64),
        Ok(_) => Err(PyValueError::new_err(format!(
            "{name} must be >= 1, got {v}"
        ))),
        Err(_) => Err(PyValueError::new_err(format!(
            "{name} must be an integer from 1 to 2^63 - 1, got {v}"
        ))),
    }
}

/// A small array copied into numpy (state snapshots; trajectories use [`view`]).
pub(crate) fn rows(py: Python<'_>, data: Vec<f64>, n: usize, w: usize) -> PyResult<Py<PyAny>> {
    let a =
        Array2::from_shape_vec((n, w), data).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}

pub(crate) fn py_to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if is_numpy_bool(v)? {
        return Ok(toml::Value::Boolean(v.is_truthy()?));
    }
    if let Some(i) = integer_of(v) {
        // an integer beyond i64 goes on as a float: the scenario's type check then names the
        // key if it wants an integer
        return Ok(match i.extract::<i64>() {
            Ok(n) => toml::Value::Integer(n),
            Err(_) => toml::Value::Float(i.extract::<f64>()?),
        });
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, val) in d.iter() {
            let k: String = k.extract()?;
            let sub = py_to_toml(&val, &format!("{key}.{k}"))?;
            t.insert(k, sub);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(items) = v.try_iter() {
        let mut out = Vec::new();
        for (i, item) in items.enumerate() {
            out.push(py_to_toml(&item?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    Err(PyValueError::new_err(format!(
        "{key}: cannot use a value of type {} in a scenario",
        type_name(v)
    )))
}

pub(crate) fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => pyo3::types::PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let l = pyo3::types::PyList::empty(py);
            for x in a {
                l.append(toml_to_py(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Exactly `N` real numbers for the argument `name`: a float64 numpy array (read in place), a
/// tuple or list of real numbers, or any 1-d sequence of them. The wrong length is a
/// ValueError, the wrong type a TypeError, both naming the argument; non-finite numbers pass
/// (the core names them).
pub(crate) fn vector<const N: usize>(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    if let Ok(a) = v.cast::<PyArray1<f64>>() {
        let ro = a.readonly();
        if let Ok(s) = ro.as_slice() {
            if s.len() == N {
                return Ok(std::array::from_fn(|i| s[i]));
            }
            return Err(to_py(Error::Length {
                field: name.into(),
                expected: N,
                got: s.len(),
            }));
        }
    }
    if let Ok(t) = v.cast::<pyo3::types::PyTuple>() {
        if t.len() == N {
            let mut out = [0.0; N];
            for (i, item) in t.iter().enumerate() {
                match real_number(&item)? {
                    Some(x) => out[i] = x,
                    None => {
                        return Err(PyTypeError::new_err(format!(
                            "{name} must be a 1-d sequence of real numbers, got {} at index {i}",
                            type_name(&item)
                        )))
                    }
                }
            }
            return Ok(out);
        }
    }
    fixed::<N>(name, real_vec(name, v)?)
}

/// A real-number argument (a Python or numpy int or float, not a bool); anything else is a
/// TypeError naming it.
pub(crate) fn real(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    if let Ok(f) = v.cast::<pyo3::types::PyFloat>() {
        return Ok(f.value());
    }
    real_number(v)?.ok_or_else(|| {
        PyTypeError::new_err(format!(
            "{name} must be a real number, got {}",
            type_name(v)
        ))
    })
}

/// A (2,) or (3,) numpy array of a small vector.
pub(crate) fn array<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, x)
}

/// A typed result of the Python package (`nhtrack.results.<class>`), built from the keyword
/// arguments in `fields`.
pub(crate) fn typed_result<'py>(
    class: &str,
    fields: Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    fields
        .py()
        .import("nhtrack.results")?
        .getattr(class)?
        .call((), Some(&fields))
}
