//! Checked conversion of a file's values to SI, naming the field of any value refused.

use dycurv_multibody::units::{Quantity, UnitSystem};

/// A value of a vehicle file that cannot be used: the field's path in the file and why.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Path of the field in the file (`assemblies.bogie.elements[2].k`).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl FieldError {
    /// An error at `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Converts values of a file in unit system `units` to SI, checking them.
#[derive(Debug, Clone, Copy)]
pub struct Conv {
    /// The file's unit system.
    pub units: UnitSystem,
}

impl Conv {
    /// `value` in SI (finite).
    pub fn v(&self, field: &str, value: f64, q: Quantity) -> Result<f64, FieldError> {
        self.units
            .to_si(value, q)
            .map_err(|e| FieldError::new(field, e.to_string()))
    }
    /// `value` in SI, which must be positive.
    pub fn pos(&self, field: &str, value: f64, q: Quantity) -> Result<f64, FieldError> {
        let si = self.v(field, value, q)?;
        if si > 0.0 {
            Ok(si)
        } else {
            Err(FieldError::new(
                field,
                format!("must be positive, got {value}"),
            ))
        }
    }
    /// `value` in SI, which must not be negative.
    pub fn nonneg(&self, field: &str, value: f64, q: Quantity) -> Result<f64, FieldError> {
        let si = self.v(field, value, q)?;
        if si >= 0.0 {
            Ok(si)
        } else {
            Err(FieldError::new(
                field,
                format!("must not be negative, got {value}"),
            ))
        }
    }
    /// Each of `values` in SI (finite).
    pub fn v3(&self, field: &str, values: [f64; 3], q: Quantity) -> Result<[f64; 3], FieldError> {
        let mut out = [0.0; 3];
        for (i, v) in values.iter().enumerate() {
            out[i] = self.v(&format!("{field}[{i}]"), *v, q)?;
        }
        Ok(out)
    }
    /// Each of `values` in SI, none negative.
    pub fn nonneg3(
        &self,
        field: &str,
        values: [f64; 3],
        q: Quantity,
    ) -> Result<[f64; 3], FieldError> {
        let mut out = [0.0; 3];
        for (i, v) in values.iter().enumerate() {
            out[i] = self.nonneg(&format!("{field}[{i}]"), *v, q)?;
        }
        Ok(out)
    }
}
