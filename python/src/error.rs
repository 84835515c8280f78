//! The one place where Rust errors become Python exceptions.
//!
//! Every fallible call of the module raises `adversar.AdversarError` (a `ValueError`) whose message
//! is the core's own, plus a `cells` list of `(row, column, reason)` when a map was at fault, so a
//! caller can point at every bad cell, as the page does from the wasm facade's errors.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyList;

pyo3::create_exception!(
    _adversar,
    AdversarError,
    PyValueError,
    "The core refused something (a map, a scenario, actions); the message is the core's."
);

/// Why a call failed.
#[derive(Debug)]
pub(crate) enum Failure {
    /// The core refused something (a map, a scenario, actions).
    Core(adversar::Error),
    /// The caller passed something the facade itself rejects (an unknown name, a wrong shape).
    Input(String),
}

impl From<adversar::Error> for Failure {
    fn from(e: adversar::Error) -> Self {
        Failure::Core(e)
    }
}

impl From<Vec<adversar::MapError>> for Failure {
    fn from(errors: Vec<adversar::MapError>) -> Self {
        Failure::Core(adversar::Error::Map(errors))
    }
}

impl From<numpy::AsSliceError> for Failure {
    fn from(e: numpy::AsSliceError) -> Self {
        Failure::Input(format!("arrays: {e}; pass C-contiguous arrays"))
    }
}

impl From<Failure> for PyErr {
    fn from(failure: Failure) -> Self {
        let (message, cells) = match &failure {
            Failure::Core(e) => (e.to_string(), map_cells(e)),
            Failure::Input(s) => (s.clone(), Vec::new()),
        };
        let err = AdversarError::new_err(message);
        Python::attach(|py| {
            // Setting an attribute on a fresh exception object cannot fail; if it did, the message
            // alone still reaches the caller.
            if let Ok(list) = PyList::new(py, cells) {
                let _ = err.value(py).setattr("cells", list);
            }
        });
        err
    }
}

/// Every bad cell of a map error as `(row, column, reason)`; `None` where the error has no place.
fn map_cells(e: &adversar::Error) -> Vec<(Option<usize>, Option<usize>, String)> {
    match e {
        adversar::Error::Map(problems) => problems
            .iter()
            .map(|p| {
                // The reason alone: the same error without its place prints no "row r, column c: ".
                let placeless = adversar::MapError { row: None, col: None, kind: p.kind.clone() };
                (p.row, p.col, placeless.to_string())
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// The module's result type: a [`Failure`] converts into a raised `AdversarError`.
pub(crate) type Result<T> = std::result::Result<T, Failure>;
