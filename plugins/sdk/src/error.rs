//! The error a plugin returns to the engine.

use thiserror::Error;

/// What went wrong inside a plugin, as the engine reports it to the user.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PluginError {
    /// The plugin's `config:` map was rejected.
    #[error("configuration rejected: {0}")]
    Config(String),
    /// The plugin could not start (device missing, resource busy, ...).
    #[error("could not start: {0}")]
    Init(String),
    /// The plugin failed while running.
    #[error("{0}")]
    Runtime(String),
    /// The hardware or its link reported a fault.
    #[error("fault: {0}")]
    Fault(String),
    /// The instrument works, but this measurement is not one the run may claim (too few
    /// readings, readings that scatter, a value out of range): recorded as not measured, with
    /// the reason, and the run goes on.
    #[error("rejected: {0}")]
    Rejected(String),
}
