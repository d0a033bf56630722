//! `planner plugins list|info`: the built-in plugins and the plugin libraries found on
//! `PLANNER_PLUGIN_PATH`, with kind, version and ABI; one plugin's documentation and schema.

use anyhow::{Result, bail};
use planner::plugin_host::Library;
use planner_sdk::abi::ABI_VERSION;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Built-in plugins and the libraries on PLANNER_PLUGIN_PATH.
    List,
    /// One plugin's documentation and configuration schema (a built-in name, a name on the
    /// path, or a library path).
    Info {
        /// The plugin.
        name: String,
    },
}

/// (name, kind, docs, schema) of the built-ins.
const BUILTINS: &[(&str, &str, &str, &str)] = &[
    (
        "depth-edge",
        "localization",
        "Depth-edge localization: distance and skew to the parallel plate edge and distance to the edge ahead from one depth frame; robust mode (default) or the paper's raster.",
        r#"{"type": "object", "properties": {"mode": {"enum": ["robust", "paper"]}, "raster_start_mm": {"type": "number"}, "segment_mm": {"type": "number"}, "segments": {"type": "integer"}, "section_mm": {"type": "number"}, "lateral_range_mm": {"type": "number"}, "search_mm": {"type": "number"}, "perpendicular_start_mm": {"type": "number"}, "perpendicular_segment_mm": {"type": "number"}, "perpendicular_segments": {"type": "integer"}, "perpendicular_range_mm": {"type": "number"}, "max_range_mm": {"type": "number"}, "max_tilt_deg": {"type": "number"}, "min_edge_points": {"type": "integer"}, "min_ahead_points": {"type": "integer"}, "max_line_residual_mm": {"type": "number"}, "max_missing_fraction": {"type": "number"}, "min_inlier_fraction": {"type": "number"}}, "additionalProperties": false}"#,
    ),
    (
        "sim",
        "drive",
        "The simulator's 4-wheel differential drive (world set in the mission's `simulation` section).",
        r#"{"type": "object"}"#,
    ),
    (
        "sim-ut",
        "probe",
        "The simulator's ultrasonic probe: spot thickness and line-scan indications over the world's flaws.",
        r#"{"type": "object"}"#,
    ),
];

fn search_path() -> Vec<PathBuf> {
    std::env::var_os("PLANNER_PLUGIN_PATH")
        .map(|v| std::env::split_paths(&v).collect())
        .unwrap_or_default()
}

pub fn run(a: Args) -> Result<ExitCode> {
    match a.command {
        Sub::List => {
            super::out(&format!(
                "{:<16} {:<13} {:<10} {:<7} where",
                "name", "kind", "version", "ABI"
            ))?;
            for (name, kind, _, _) in BUILTINS {
                super::out(&format!(
                    "{name:<16} {kind:<13} {:<10} {:<7} built in",
                    env!("CARGO_PKG_VERSION"),
                    ABI_VERSION.to_string()
                ))?;
            }
            for dir in search_path() {
                let Ok(entries) = std::fs::read_dir(&dir) else {
                    continue;
                };
                let mut files: Vec<PathBuf> = entries
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "so"))
                    .collect();
                files.sort();
                for f in files {
                    match Library::open(&f) {
                        Ok(l) => super::out(&format!(
                            "{:<16} {:<13} {:<10} {:<7} {}",
                            l.name,
                            l.kind.map_or("unknown", |k| k.name()),
                            l.version,
                            l.abi.to_string(),
                            f.display()
                        ))?,
                        Err(e) => super::out(&format!("{:<16} {e}", "-"))?,
                    }
                }
            }
        }
        Sub::Info { name } => {
            if let Some((n, kind, docs, schema)) = BUILTINS.iter().find(|b| b.0 == name) {
                super::out(&format!(
                    "{n} ({kind}, built in, ABI {ABI_VERSION})\n{docs}\nconfig schema:\n{schema}"
                ))?;
            } else {
                let path = planner::plugin_host::locate(&name, None, "depth-edge, sim, sim-ut")?;
                let l = Library::open(&path)?;
                if l.kind.is_none() {
                    bail!("{}: unknown plugin kind", path.display());
                }
                super::out(&format!(
                    "{} ({}, version {}, ABI {}, {})\n{}\nconfig schema:\n{}",
                    l.name,
                    l.kind.map_or("unknown", |k| k.name()),
                    l.version,
                    l.abi,
                    path.display(),
                    l.docs,
                    l.config_schema
                ))?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
