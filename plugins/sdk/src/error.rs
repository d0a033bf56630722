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
}
