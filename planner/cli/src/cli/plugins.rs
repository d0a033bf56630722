//! `planner plugins list|info`: the built-in plugins and the plugin libraries found on
//! `PLANNER_PLUGIN_PATH`, with kind, version and ABI; one plugin's documentation, its settings
//! (type, default, description, read from its schema) and the schema itself.

use anyhow::{Result, bail};
use planner_exec::registry::BUILTINS;
use planner_plugin_host::Library;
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
    /// Write a buildable skeleton of a new plugin crate.
    New {
        /// The plugin's name (lower case, dashes allowed).
        name: String,
        /// What it implements.
        #[arg(long, value_enum)]
        kind: NewKind,
        /// Folder to create (default: the name).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Build against a checkout of the SDK at this path (a `[patch]` in the new crate)
        /// instead of the published planner-sdk of this planner's version.
        #[arg(long)]
        sdk: Option<PathBuf>,
    },
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum NewKind {
    Localizer,
    Drive,
    Probe,
    FrameSource,
}

/// The trait implementation of a skeleton, by kind.
fn skeleton_impl(kind: NewKind, ty: &str, name: &str) -> String {
    match kind {
        NewKind::Localizer => format!(
            "impl Localizer for {ty} {{\n    fn name(&self) -> &str {{\n        \"{name}\"\n    }}\n\n    fn localize(&mut self, frame: &DepthFrame<'_>, ctx: &LocalizationContext<'_>) -> Result<Localization, PluginError> {{\n        let _ = (frame, ctx, &self.config);\n        // Find the edge here; refuse rather than guess.\n        Ok(Localization::Refused(Refusal {{ reason: \"not written yet\".into(), quality: None }}))\n    }}\n}}\n"
        ),
        NewKind::Drive => format!(
            "impl Drive for {ty} {{\n    fn name(&self) -> &str {{\n        \"{name}\"\n    }}\n\n    fn command(&mut self, speeds: WheelSpeeds, dt: f64) -> Result<(), PluginError> {{\n        // Send the wheel speeds (m/s); never block or retry.\n        let _ = (speeds, dt, &self.config);\n        Ok(())\n    }}\n\n    fn encoders(&mut self) -> Result<EncoderCounts, PluginError> {{\n        Ok(EncoderCounts::default())\n    }}\n\n    fn stop(&mut self) -> Result<(), PluginError> {{\n        Ok(())\n    }}\n}}\n"
        ),
        NewKind::Probe => format!(
            "impl Probe for {ty} {{\n    fn name(&self) -> &str {{\n        \"{name}\"\n    }}\n\n    fn sample(&mut self) -> Result<ScanSample, PluginError> {{\n        let _ = &self.config;\n        Ok(ScanSample::new(1.0, None))\n    }}\n\n    fn gauge(&mut self) -> Result<GaugeReading, PluginError> {{\n        Err(PluginError::Runtime(\"not written yet\".into()))\n    }}\n}}\n"
        ),
        NewKind::FrameSource => format!(
            "impl FrameSource for {ty} {{\n    fn name(&self) -> &str {{\n        \"{name}\"\n    }}\n\n    fn intrinsics(&self) -> Intrinsics {{\n        Intrinsics::D435_848X480\n    }}\n\n    fn frame(&mut self, time_s: f64) -> Result<Option<&[u16]>, PluginError> {{\n        let _ = (time_s, &self.config);\n        Ok(None)\n    }}\n}}\n"
        ),
    }
}

fn new_plugin(
    name: &str,
    kind: NewKind,
    out: Option<PathBuf>,
    sdk: Option<&std::path::Path>,
) -> Result<()> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
    {
        bail!("plugin name {name:?}: use lower-case letters, digits and dashes");
    }
    let dir = out.unwrap_or_else(|| PathBuf::from(name));
    if dir.exists() {
        bail!("{} exists already; choose another --out", dir.display());
    }
    // By version, as a stranger takes it; a checkout of the SDK only as an override.
    let patch = match sdk {
        Some(sdk) => {
            let sdk = sdk
                .canonicalize()
                .map_err(|e| anyhow::anyhow!("--sdk {}: {e}", sdk.display()))?;
            if !sdk.join("Cargo.toml").is_file() {
                bail!("--sdk {}: no Cargo.toml there", sdk.display());
            }
            format!(
                "[patch.crates-io]\nplanner-sdk = {{ path = {:?} }}\n",
                sdk.display().to_string()
            )
        }
        None => "# To build against a checkout of the planner instead of the published SDK:\n\
                 # [patch.crates-io]\n# planner-sdk = { path = \"../planner/plugins/sdk\" }\n"
            .into(),
    };
    let lib = name.replace('-', "_");
    let ty: String = name
        .split('-')
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect();
    let (kind_word, imports) = match kind {
        NewKind::Localizer => (
            "localizer",
            "DepthFrame, Localization, LocalizationContext, Localizer, PluginError, Refusal",
        ),
        NewKind::Drive => ("drive", "Drive, EncoderCounts, PluginError, WheelSpeeds"),
        NewKind::Probe => ("probe", "GaugeReading, PluginError, Probe, ScanSample"),
        NewKind::FrameSource => ("frame_source", "FrameSource, Intrinsics, PluginError"),
    };
    std::fs::create_dir_all(dir.join("src"))?;
    super::write_file(
        &dir.join("Cargo.toml"),
        &format!(
            "[package]\nname = \"{name}\"\nversion = \"0.1.0\"\nedition = \"2024\"\n\n[lib]\nname = \"{lib}\"\ncrate-type = [\"cdylib\"]\n\n[dependencies]\n# The SDK of the planner this was made with (plugin ABI {ABI_VERSION}).\nplanner-sdk = \"{}\"\nserde = {{ version = \"1\", features = [\"derive\"] }}\nserde_json = \"1\"\n\n{patch}\n# Not part of the planner's workspace.\n[workspace]\n",
            planner_sdk::VERSION
        ),
    )?;
    super::write_file(
        &dir.join("src/lib.rs"),
        &format!(
            "//! The {name} plugin ({kind_word}). Build with `cargo build --release`, then name it in a\n//! mission with PLANNER_PLUGIN_PATH=target/release. See the planner SDK's README.\n\nuse planner_sdk::{{{imports}}};\n\n/// The plugin's settings: the mission's `config:` map.\n#[derive(Debug, Default, serde::Deserialize)]\n#[serde(deny_unknown_fields)]\npub struct Config {{}}\n\n/// The plugin.\npub struct {ty} {{\n    config: Config,\n}}\n\n{}\nplanner_sdk::export_plugin! {{\n    kind: {kind_word},\n    name: \"{name}\",\n    version: env!(\"CARGO_PKG_VERSION\"),\n    schema: r#\"{{\"type\": \"object\", \"additionalProperties\": false}}\"#,\n    docs: \"What {name} does.\",\n    plugin: {ty},\n    create: |text: &str| {{\n        let config = if text.trim().is_empty() || text.trim() == \"null\" {{\n            Config::default()\n        }} else {{\n            serde_json::from_str(text).map_err(|e| PluginError::Config(e.to_string()))?\n        }};\n        Ok({ty} {{ config }})\n    }},\n}}\n",
            skeleton_impl(kind, &ty, name)
        ),
    )?;
    super::out(&format!(
        "wrote {0}/Cargo.toml and {0}/src/lib.rs; build with: cd {0} && cargo build --release",
        dir.display()
    ))?;
    Ok(())
}

/// One setting of a plugin, as its settings' schema describes it.
#[derive(Debug, PartialEq)]
struct Setting {
    name: String,
    kind: String,
    default: Option<String>,
    description: String,
}

/// The settings a JSON Schema describes: each property with its type (or allowed values), its
/// default and its description, references into `$defs` followed.
fn settings(schema: &str) -> Vec<Setting> {
    let Ok(root) = serde_json::from_str::<serde_json::Value>(schema) else {
        return Vec::new();
    };
    let resolve = |v: &serde_json::Value| -> serde_json::Value {
        let mut v = v.clone();
        // A property given as a reference (or a one-element allOf around one), as schemars
        // writes enums and structs.
        for _ in 0..4 {
            let target = v["$ref"]
                .as_str()
                .or_else(|| v["allOf"][0]["$ref"].as_str())
                .and_then(|r| r.strip_prefix("#/"))
                .map(|r| r.split('/').fold(&root, |node, key| &node[key]).clone());
            match target {
                Some(t) => {
                    let mut merged = t;
                    for key in ["description", "default"] {
                        if !v[key].is_null() {
                            merged[key] = v[key].clone();
                        }
                    }
                    v = merged;
                }
                None => break,
            }
        }
        v
    };
    let kind = |p: &serde_json::Value| -> String {
        if let Some(values) = p["enum"].as_array() {
            return values
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(" | ");
        }
        if let Some(one_of) = p["oneOf"].as_array() {
            let values: Vec<String> = one_of
                .iter()
                .filter_map(|o| o["const"].as_str().or(o["enum"][0].as_str()))
                .map(|v| format!("{v:?}"))
                .collect();
            if !values.is_empty() {
                return values.join(" | ");
            }
        }
        match &p["type"] {
            serde_json::Value::String(t) => t.clone(),
            serde_json::Value::Array(ts) => ts
                .iter()
                .filter_map(|t| t.as_str())
                .collect::<Vec<_>>()
                .join(" or "),
            _ => "see schema".into(),
        }
    };
    let Some(props) = root["properties"].as_object() else {
        return Vec::new();
    };
    props
        .iter()
        .map(|(name, p)| {
            let p = resolve(p);
            Setting {
                name: name.clone(),
                kind: kind(&p),
                default: (!p["default"].is_null()).then(|| p["default"].to_string()),
                description: p["description"]
                    .as_str()
                    .unwrap_or("")
                    .split_whitespace()
                    .collect::<Vec<_>>()
                    .join(" "),
            }
        })
        .collect()
}

/// The settings as a table for people, or a line saying there are none.
fn settings_text(schema: &str) -> String {
    let rows = settings(schema);
    if rows.is_empty() {
        return "settings: none\n".into();
    }
    let w = rows.iter().map(|r| r.name.len()).max().unwrap_or(0);
    let mut out = String::from("settings (name, type, default, what it is):\n");
    for r in rows {
        out.push_str(&format!(
            "  {:<w$}  {}  default {}  {}\n",
            r.name,
            r.kind,
            r.default.as_deref().unwrap_or("none"),
            r.description
        ));
    }
    out
}

pub fn run(a: Args) -> Result<ExitCode> {
    match a.command {
        Sub::List => {
            super::out(&format!(
                "{:<16} {:<13} {:<10} {:<7} where",
                "name", "kind", "version", "ABI"
            ))?;
            for b in BUILTINS {
                super::out(&format!(
                    "{:<16} {:<13} {:<10} {:<7} built in",
                    b.name,
                    b.kind.name(),
                    env!("CARGO_PKG_VERSION"),
                    ABI_VERSION.to_string()
                ))?;
            }
            for dir in planner_plugin_host::plugin_path() {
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
        Sub::New {
            name,
            kind,
            out,
            sdk,
        } => new_plugin(&name, kind, out, sdk.as_deref())?,
        Sub::Info { name } => {
            let found: Vec<_> = BUILTINS.iter().filter(|b| b.name == name).collect();
            if !found.is_empty() {
                for b in found {
                    let schema = (b.schema)();
                    super::out(&format!(
                        "{} ({}, built in, ABI {ABI_VERSION})\n{}\n{}config schema:\n{schema}",
                        b.name,
                        b.kind.name(),
                        b.docs,
                        settings_text(&schema)
                    ))?;
                }
            } else {
                let path = planner_plugin_host::locate(
                    &name,
                    None,
                    &BUILTINS
                        .iter()
                        .map(|b| b.name)
                        .collect::<Vec<_>>()
                        .join(", "),
                    planner_plugin_host::Trust {
                        mission_paths: true,
                    },
                )?;
                let l = Library::open(&path)?;
                if l.kind.is_none() {
                    bail!("{}: unknown plugin kind", path.display());
                }
                super::out(&format!(
                    "{} ({}, version {}, ABI {}, {})\n{}\n{}config schema:\n{}",
                    l.name,
                    l.kind.map_or("unknown", |k| k.name()),
                    l.version,
                    l.abi,
                    path.display(),
                    l.docs,
                    settings_text(&l.config_schema),
                    l.config_schema
                ))?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
