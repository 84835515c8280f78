//! The one place where Rust errors become JavaScript exceptions.
//!
//! Every fallible method of the facade returns `Result<_, JsValue>` built here: a JS `Error` whose
//! message is the core's, plus a `cells` array of [`MapProblem`] when a map was at fault, so the
//! page can highlight every bad cell from a thrown error too.

use wasm_bindgen::JsValue;

use crate::dto::MapProblem;

/// Why a facade call failed.
#[derive(Debug)]
pub(crate) enum Failure {
    /// The core refused something (a map, a scenario, actions).
    Core(adversar::Error),
    /// The caller passed something the facade itself rejects (an unknown policy name, bad JSON).
    Input(String),
}

impl From<adversar::Error> for Failure {
    fn from(e: adversar::Error) -> Self {
        Failure::Core(e)
    }
}

impl Failure {
    /// The message shown to a person.
    pub(crate) fn message(&self) -> String {
        match self {
            Failure::Core(e) => e.to_string(),
            Failure::Input(s) => s.clone(),
        }
    }
}

/// Converts a failure into a thrown JS `Error`, with `cells` for map errors.
pub(crate) fn into_js_error(failure: Failure) -> JsValue {
    let error = js_sys::Error::new(&failure.message());
    if let Failure::Core(adversar::Error::Map(problems)) = &failure {
        let cells: Vec<MapProblem> = problems.iter().map(MapProblem::from_core).collect();
        if let Ok(value) = serde_wasm_bindgen::to_value(&cells) {
            // Setting a property on a fresh Error object cannot fail; ignoring the flag is safe.
            let _ = js_sys::Reflect::set(&error, &JsValue::from_str("cells"), &value);
        }
    }
    error.into()
}

/// Serialises a boundary value; a failure here is a bug in a DTO, reported like any other error.
pub(crate) fn to_js<T: serde::Serialize>(value: &T) -> Result<JsValue, JsValue> {
    serde_wasm_bindgen::to_value(value).map_err(|e| into_js_error(Failure::Input(format!("serialise: {e}"))))
}
