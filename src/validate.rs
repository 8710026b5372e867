//! Small checks shared by every constructor: each returns an [`Error`] naming the field.

use crate::error::{Error, Result};

/// `value` must be finite.
pub fn finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite {
            field: field.to_owned(),
            value,
        })
    }
}

/// `value` must be finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<f64> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::NonPositive {
            field: field.to_owned(),
            value,
        })
    }
}

/// `value` must be finite and non-negative.
pub fn non_negative(field: &str, value: f64) -> Result<f64> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::Negative {
            field: field.to_owned(),
            value,
        })
    }
}

/// Every entry of `values` must be finite; the error names `field[i]`.
pub fn all_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => finite(&format!("{field}[{i}]"), values[i]).map(|_| ()),
    }
}

/// Every entry of `values` must be finite and positive; the error names `field[i]`.
pub fn all_positive(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|&v| !(v.is_finite() && v > 0.0)) {
        None => Ok(()),
        Some(i) => positive(&format!("{field}[{i}]"), values[i]).map(|_| ()),
    }
}

/// `values` must have exactly `expected` entries.
pub fn length(field: &str, got: usize, expected: usize) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(Error::Length {
            field: field.to_owned(),
            expected,
            got,
        })
    }
}
