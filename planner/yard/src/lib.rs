//! The yard: a delivery of plates inspected by several crawlers. The office keeps the queue in
//! a database (SQLite or PostgreSQL), plans plates onto crews ([`schedule`]), and talks with
//! the crawlers and the commands over Zenoh ([`proto`]); each crawler runs its plates with the
//! same executor as `planner run` and uploads each run exactly once ([`crawler`]).

pub mod client;
pub mod crawler;
pub mod db;
pub mod delivery;
pub mod kit;
pub mod net;
pub mod office;
pub mod page;
pub mod plates;
pub mod proto;
pub mod schedule;

/// What can go wrong in the yard.
#[derive(Debug, thiserror::Error)]
pub enum YardError {
    /// A config or URL that cannot be used.
    #[error("{0}")]
    Config(String),
    /// The database refused or failed (named with what was being done).
    #[error("database: {0}")]
    Database(String),
    /// Zenoh could not do what was asked.
    #[error("network: {0}")]
    Network(String),
    /// No office answered.
    #[error("the office did not answer (is `planner yard serve` running, and --connect right?)")]
    Unreachable,
    /// The office (or the database) refused, and said why.
    #[error("refused: {0}")]
    Refused(String),
    /// A file of the crawler's cache.
    #[error("{0}")]
    Io(String),
}
