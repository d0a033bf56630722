//! Command-line parsing and dispatch; one module per subcommand. Errors are reported for
//! people here, with anyhow; the library returns typed errors.

mod plan;
mod schema;
mod validate;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exit code for a plan that cannot be driven as it stands.
pub const EXIT_INFEASIBLE: u8 = 3;

/// Plans and runs autonomous ultrasonic inspections of steel plate.
#[derive(Debug, Parser)]
#[command(name = "planner", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Check a mission file and print what it resolves to.
    Validate(validate::Args),
    /// Plan a mission: legs, coverage and time, as a table, JSON and an SVG map.
    Plan(plan::Args),
    /// Print the JSON Schema of mission files (for editor completion).
    Schema(schema::Args),
}

/// Runs the command line.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Validate(a) => validate::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Schema(a) => schema::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
