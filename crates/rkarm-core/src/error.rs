//! The one error type of the core. Every fallible function returns
//! `Result<T, CoreError>`; the binding maps each variant to a Python exception.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum CoreError {
    /// A method file (or method given as arrays) is malformed or inconsistent.
    #[error("{file}: key '{key}': {message}")]
    MethodFile { file: String, key: String, message: String },

    /// A model file (URDF) is malformed or describes what the models cannot
    /// hold; `element` names the link, joint or option.
    #[error("{file}: {element}: {message}")]
    ModelFile { file: String, element: String, message: String },

    /// No method of that name or alias is registered.
    #[error("unknown method '{name}'{}", suggest(.suggestions))]
    UnknownMethod { name: String, suggestions: Vec<String> },

    /// An argument has a value the integrator cannot use.
    #[error("{arg}: {message}")]
    InvalidArgument { arg: String, message: String },

    /// The right-hand side failed (for a Python callable, the Python error is
    /// kept by the binding; this carries its summary).
    #[error("the right-hand side failed at t = {t}: {message}")]
    Callback { t: f64, message: String },

    /// The run was interrupted (Ctrl-C); the driver keeps what it computed.
    #[error("interrupted at t = {t}")]
    Interrupted { t: f64 },
}

fn suggest(s: &[String]) -> String {
    if s.is_empty() {
        "; `rkarm methods` lists the available methods".to_string()
    } else {
        format!("; did you mean {}?", s.join(", "))
    }
}

impl CoreError {
    pub fn invalid(arg: &str, message: impl Into<String>) -> Self {
        CoreError::InvalidArgument { arg: arg.to_string(), message: message.into() }
    }
    pub fn file(file: &str, key: &str, message: impl Into<String>) -> Self {
        CoreError::MethodFile { file: file.to_string(), key: key.to_string(), message: message.into() }
    }
}

pub type Result<T> = std::result::Result<T, CoreError>;
