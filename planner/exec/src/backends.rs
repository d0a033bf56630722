//! The built-in back ends, chosen by name from the mission: the simulator's camera, drive and
//! probe (sharing one world) and the depth-edge localizer, or the libraries the mission names;
//! each created on the thread it runs on: its own for libraries and hardware, the loop's for
//! the built-in back ends that are computation only (see [`super::isolate`]).

use super::isolate::{Backend, Inline, Isolated, SpawnError};
use crate::registry;
use planner_depth_edge::DepthEdge;
use planner_mission::file::DefectKindFile;
use planner_mission::model::{Mission, SourceSpec};
use planner_plugin_host::{
    HostError, LibDrive, LibFrameSource, LibLocalizer, LibProbe, Library, Trust, locate,
};
use planner_sdk::abi::PluginKind;
use planner_sdk::math::Point2;
use planner_sdk::{Drive, FrameSource, Localizer, Probe};
use planner_sim::{
    Defect, DefectKind, SharedWorld, SimCamera, SimDrive, SimProbe, TruthProbe, World, WorldConfig,
};
use thiserror::Error;

/// Why the back ends could not be set up.
#[derive(Debug, Error)]
pub enum BackendError {
    /// A plugin library could not be used.
    #[error("{slot}: {error}")]
    Library {
        /// The mission slot.
        slot: &'static str,
        /// What went wrong (in the message, not a source: it would be printed twice).
        error: planner_plugin_host::HostError,
    },
    /// A built-in back end could not be opened (no device, no support in this build).
    #[error("{slot}: {name}: {reason}")]
    Open {
        /// The mission slot.
        slot: &'static str,
        /// The plugin.
        name: String,
        /// What it said.
        reason: String,
    },
    /// The back end's thread could not be started, or its constructor panicked.
    #[error("{slot}: {reason}")]
    Spawn {
        /// The mission slot.
        slot: &'static str,
        /// What happened.
        reason: String,
    },
    /// The plugin rejected its configuration.
    #[error("{slot}: plugin {name} rejected its configuration: {message}")]
    Config {
        /// The mission slot.
        slot: &'static str,
        /// The plugin.
        name: String,
        /// Its message.
        message: String,
    },
}

/// The plugins a run talks to (see [`super::isolate`]), and the simulator's ground truth for
/// the report.
pub struct Backends {
    /// Depth frames.
    pub source: Backend<Box<dyn FrameSource>>,
    /// Localizer.
    pub localizer: Backend<Box<dyn Localizer>>,
    /// Drive.
    pub drive: Backend<Box<dyn Drive>>,
    /// Probe.
    pub probe: Backend<Box<dyn Probe>>,
    /// Ground truth, in simulation only: the run hands it to its truth sink, its one reader.
    pub truth: Option<TruthProbe>,
    /// A back end is real hardware (a CAN drive, a live camera): the run keeps the wall
    /// clock's pace, whatever else is simulated.
    pub real_time: bool,
}

/// Puts a back end that cannot fail to be made on a thread of its own, made there by `make`.
pub fn on_thread<T: ?Sized + 'static>(
    thread: &'static str,
    make: impl FnOnce() -> Box<T> + Send + 'static,
    name: fn(&T) -> &str,
) -> Backend<Box<T>> {
    spawn(thread, move || Ok(make()), name)
        .unwrap_or_else(|e| panic!("cannot start the {thread} thread: {e}"))
}

/// Whether the mission's built-in back ends include real hardware: the Scorpion 2 on a
/// SocketCAN interface, or a live RealSense camera (not a recording).
pub fn needs_real_time(m: &Mission) -> bool {
    let can = m.drive.plugin == planner_scorpion2_can::NAME
        && m.drive
            .config
            .get("interface")
            .and_then(|v| v.as_str())
            .is_some_and(|i| i != "sim");
    let camera = matches!(&m.localization.source, SourceSpec::Realsense(c) if c.file.is_none());
    let instrument = |name: &str, key: &str| {
        m.probe.plugin.plugin == name
            && m.probe
                .plugin
                .config
                .get(key)
                .and_then(|v| v.as_str())
                .is_some_and(|p| p != "sim")
    };
    let probe =
        instrument(planner_cygnus::NAME, "port") || instrument(planner_peak::NAME, "address");
    can || camera || probe
}

/// The simulated world a mission describes.
pub fn world(m: &Mission) -> World {
    let s = &m.simulation;
    let profile = if s.profile == "exact" {
        planner_scene::Profile::EXACT
    } else {
        planner_scene::profile::by_name(&s.profile).unwrap_or(planner_scene::Profile::EXACT)
    };
    World::new(WorldConfig {
        seed: s.seed,
        length: m.plate.length,
        width: m.plate.width,
        thickness: m.plate.thickness,
        thickness_variation: s.thickness_variation,
        defects: s
            .defects
            .iter()
            .map(|d| Defect {
                kind: match d.kind {
                    DefectKindFile::Lamination => DefectKind::Lamination,
                    DefectKindFile::Inclusion => DefectKind::Inclusion,
                },
                x: d.x,
                y: d.y,
                diameter: d.diameter,
                depth: d.depth,
            })
            .collect(),
        start: m.start.pose,
        track_width: m.crawler.track_width,
        skid_factor: 1.0,
        wheel_radius: m.crawler.wheel_radius,
        counts_per_rev: m.crawler.encoder_counts_per_rev,
        motor_mismatch: s.motor_mismatch,
        slip: s.slip,
        footprint: (m.crawler.footprint_length, m.crawler.footprint_width),
        probe: Point2::new(m.probe.x, m.probe.y),
        beam: m.probe.beam,
        gate: m.probe.gate,
        mount: m.crawler.camera.mount,
        pitch_error: s.pitch_error,
        roll_error: s.roll_error,
        camera_offset_error: s.camera_offset_error,
        edge_radius: s.edge_radius,
        bow: s.bow,
        vibration: s.vibration,
        intrinsics: m.crawler.camera.intrinsics,
        profile,
        blank_frames_after: s.blank_frames_after,
        drive_silent_after: s.drive_silent_after,
    })
}

/// A built-in back end's refusal: its configuration, or opening it.
fn opened(slot: &'static str, name: &str, e: planner_sdk::PluginError) -> BackendError {
    match e {
        planner_sdk::PluginError::Config(message) => BackendError::Config {
            slot,
            name: name.into(),
            message,
        },
        other => BackendError::Open {
            slot,
            name: name.into(),
            reason: other.to_string(),
        },
    }
}

/// What the mission says about the crawler that a CAN drive needs.
pub fn crawler(m: &Mission) -> planner_scorpion2_can::Crawler {
    planner_scorpion2_can::Crawler {
        wheel_radius: m.crawler.wheel_radius,
        counts_per_rev: m.crawler.encoder_counts_per_rev as f64,
    }
}

/// The simulator's crawler under simulated CAN drives: their wheel speeds move it.
struct WorldPlant(SharedWorld);

impl planner_scorpion2_can::Plant for WorldPlant {
    fn step(&mut self, left: f64, right: f64, dt: f64) {
        planner_sim::lock(&self.0).step(planner_sdk::WheelSpeeds { left, right }, dt);
    }

    fn wheel_turns(&self) -> (f64, f64) {
        planner_sim::lock(&self.0).wheel_turns()
    }
}

/// The simulated plate under the probe, for an instrument's own simulator: its time is the
/// mission's, or the wall's for a check where nothing drives the world on.
struct WorldSpecimen(SharedWorld, Option<std::time::Instant>);

impl planner_sdk::Specimen for WorldSpecimen {
    fn time(&self) -> f64 {
        match self.1 {
            Some(t) => t.elapsed().as_secs_f64(),
            None => planner_sim::lock(&self.0).time(),
        }
    }

    fn gauge(&mut self) -> planner_sdk::GaugeReading {
        planner_sim::lock(&self.0).gauge()
    }

    fn sample(&mut self) -> planner_sdk::ScanSample {
        planner_sim::lock(&self.0).scan_sample()
    }

    fn thickness(&self) -> f64 {
        let w = planner_sim::lock(&self.0);
        w.thickness_at(w.probe_point())
    }
}

/// Loads the plugin library a slot names and creates its instance from the slot's config.
fn library<T>(
    m: &Mission,
    trust: Trust,
    slot: &'static str,
    name: &str,
    builtins: &str,
    config: &serde_json::Value,
    create: fn(&std::sync::Arc<Library>, &str) -> Result<T, HostError>,
) -> Result<T, BackendError> {
    let wrap = |error| BackendError::Library { slot, error };
    let path = locate(name, m.dir.as_deref(), builtins, trust).map_err(wrap)?;
    let lib = Library::open(&path).map_err(wrap)?;
    let text = if config.is_null() {
        String::new()
    } else {
        config.to_string()
    };
    create(&lib, &text).map_err(wrap)
}

/// Creates one back end on a thread of its own.
fn spawn<T: ?Sized + 'static>(
    slot: &'static str,
    make: impl FnOnce() -> Result<Box<T>, BackendError> + Send + 'static,
    name: fn(&T) -> &str,
) -> Result<Backend<Box<T>>, BackendError> {
    Isolated::spawn(slot, make, move |b| name(b).to_string())
        .map(Backend::Isolated)
        .map_err(|e| made(slot, e))
}

/// Creates one back end that is computation only on the loop's thread.
fn inline<T: ?Sized + 'static>(
    slot: &'static str,
    make: impl FnOnce() -> Result<Box<T>, BackendError>,
    name: fn(&T) -> &str,
) -> Result<Backend<Box<T>>, BackendError> {
    Inline::make(make, move |b| name(b).to_string())
        .map(Backend::Inline)
        .map_err(|e| made(slot, e))
}

fn made(slot: &'static str, e: SpawnError<BackendError>) -> BackendError {
    match e {
        SpawnError::Failed(e) => e,
        other => BackendError::Spawn {
            slot,
            reason: other.to_string(),
        },
    }
}

/// The mission's probe; an instrument's simulator counts time from `wall` when given (a check
/// on the bench), else the world's.
fn make_probe(
    mm: &Mission,
    world: SharedWorld,
    trust: Trust,
    wall: Option<std::time::Instant>,
) -> Result<Box<dyn Probe>, BackendError> {
    Ok(match mm.probe.plugin.plugin.as_str() {
        registry::SIM_PROBE => Box::new(SimProbe::new(world)),
        planner_cygnus::NAME => Box::new(
            planner_cygnus::open(
                &mm.probe.plugin.config.to_string(),
                mm.plate.material.longitudinal_velocity(),
                mm.plate.thickness,
                Some(Box::new(WorldSpecimen(world, wall))),
            )
            .map_err(|e| opened("probe", planner_cygnus::NAME, e))?,
        ),
        planner_peak::NAME => Box::new(
            planner_peak::open(
                &mm.probe.plugin.config.to_string(),
                planner_peak::Plate {
                    thickness: mm.plate.thickness,
                    velocity: mm.plate.material.longitudinal_velocity(),
                    gate: mm.probe.gate,
                },
                mm.dir.as_deref(),
                Some(Box::new(WorldSpecimen(world, wall))),
            )
            .map_err(|e| opened("probe", planner_peak::NAME, e))?,
        ),
        other => Box::new(library(
            mm,
            trust,
            "probe",
            other,
            &registry::names(PluginKind::Probe),
            &mm.probe.plugin.config,
            LibProbe::new,
        )?),
    })
}

/// The mission's probe alone, for `planner probe check`: nothing else is built, nothing moves,
/// and a simulated instrument streams at the wall clock's pace.
pub fn probe_for_check(m: &Mission, trust: Trust) -> Result<Box<dyn Probe>, BackendError> {
    let world = planner_sim::shared(world(m));
    make_probe(m, world, trust, Some(std::time::Instant::now()))
}

/// Sets up the mission's back ends, each created on the thread it will run on, loading plugin
/// libraries only from `PLANNER_PLUGIN_PATH`.
pub fn build(m: &Mission) -> Result<Backends, BackendError> {
    build_trusting(m, Trust::default())
}

/// [`build`], loading plugin libraries from where `trust` allows.
pub fn build_trusting(m: &Mission, trust: Trust) -> Result<Backends, BackendError> {
    let shared = planner_sim::shared(world(m));
    let mission = std::sync::Arc::new(m.clone());
    let loc = &m.localization.plugin;
    let localizer = match loc.plugin.as_str() {
        planner_depth_edge::NAME => {
            let text = if loc.config.is_null() {
                String::new()
            } else {
                loc.config.to_string()
            };
            inline(
                "localization",
                || -> Result<Box<dyn Localizer>, BackendError> {
                    Ok(Box::new(DepthEdge::from_config_json(&text).map_err(
                        |e| BackendError::Config {
                            slot: "localization",
                            name: loc.plugin.clone(),
                            message: e.to_string(),
                        },
                    )?))
                },
                |b| b.name(),
            )?
        }
        other => {
            let (mm, other) = (mission.clone(), other.to_string());
            spawn(
                "localization",
                move || -> Result<Box<dyn Localizer>, BackendError> {
                    Ok(Box::new(library(
                        &mm,
                        trust,
                        "localization",
                        &other,
                        &registry::names(PluginKind::Localizer),
                        &mm.localization.plugin.config,
                        LibLocalizer::new,
                    )?))
                },
                |b| b.name(),
            )?
        }
    };
    let world = shared.clone();
    let source = match m.localization.source.clone() {
        SourceSpec::Sim => inline(
            "localization.source",
            || -> Result<Box<dyn FrameSource>, BackendError> {
                Ok(Box::new(SimCamera::new(world)))
            },
            |b| b.name(),
        )?,
        SourceSpec::Realsense(cfg) => {
            let mm = mission.clone();
            spawn(
                "localization.source",
                move || -> Result<Box<dyn FrameSource>, BackendError> {
                    planner_realsense::open(mm.in_folder(&cfg))
                        .map_err(|e| opened("localization.source", planner_realsense::NAME, e))
                },
                |b| b.name(),
            )?
        }
        SourceSpec::Library { name, config } => {
            let mm = mission.clone();
            spawn(
                "localization.source",
                move || -> Result<Box<dyn FrameSource>, BackendError> {
                    Ok(Box::new(library(
                        &mm,
                        trust,
                        "localization.source",
                        &name,
                        &registry::names(PluginKind::FrameSource),
                        &config,
                        LibFrameSource::new,
                    )?))
                },
                |b| b.name(),
            )?
        }
    };
    let (mm, world) = (mission.clone(), shared.clone());
    let drive = if m.drive.plugin == registry::SIM_DRIVE {
        inline(
            "drive",
            || -> Result<Box<dyn Drive>, BackendError> { Ok(Box::new(SimDrive::new(world))) },
            |b| b.name(),
        )?
    } else {
        spawn(
            "drive",
            move || -> Result<Box<dyn Drive>, BackendError> {
                Ok(match mm.drive.plugin.as_str() {
                    planner_scorpion2_can::NAME => planner_scorpion2_can::open(
                        &mm.drive.config.to_string(),
                        crawler(&mm),
                        Some(Box::new(WorldPlant(world))),
                    )
                    .map_err(|e| opened("drive", planner_scorpion2_can::NAME, e))?,
                    other => Box::new(library(
                        &mm,
                        trust,
                        "drive",
                        other,
                        &registry::names(PluginKind::Drive),
                        &mm.drive.config,
                        LibDrive::new,
                    )?),
                })
            },
            |b| b.name(),
        )?
    };
    let (mm, world) = (mission.clone(), shared.clone());
    // The instruments' simulators speak their wire protocols over a port: only the plain
    // simulated probe is computation only.
    let probe = if m.probe.plugin.plugin == registry::SIM_PROBE {
        inline(
            "probe",
            || make_probe(&mm, world, trust, None),
            |b| b.name(),
        )?
    } else {
        spawn(
            "probe",
            move || make_probe(&mm, world, trust, None),
            |b| b.name(),
        )?
    };
    Ok(Backends {
        source,
        localizer,
        drive,
        probe,
        // The simulator's truth means nothing about frames from a real camera.
        truth: (!matches!(m.localization.source, SourceSpec::Realsense(_)))
            .then(|| TruthProbe::new(shared)),
        real_time: needs_real_time(m),
    })
}

#[cfg(test)]
mod tests {
    use super::needs_real_time;
    use crate::registry::BUILTINS;
    use planner_sdk::abi::PluginKind;
    use std::path::Path;

    /// Every built-in the registry lists (and so `planner plugins` shows) is one the executor
    /// builds by that name: a mission naming it gets it, not a search for a library.
    #[test]
    fn every_listed_built_in_is_built_by_its_name() {
        for b in BUILTINS {
            let (file, edit): (&str, Box<dyn Fn(String) -> String>) = match b.kind {
                PluginKind::Localizer => (
                    "receipt-2x1-steel.yaml",
                    Box::new(|t: String| {
                        t.replace("plugin: depth-edge", &format!("plugin: {}", b.name))
                    }),
                ),
                PluginKind::FrameSource => (
                    "receipt-2x1-steel.yaml",
                    Box::new(|t: String| {
                        t.replace(
                            "localization:\n",
                            &format!("localization:\n  source: {}\n", b.name),
                        )
                    }),
                ),
                PluginKind::Drive if b.name == planner_scorpion2_can::NAME => {
                    ("scorpion2-cia402.yaml", Box::new(|t| t))
                }
                PluginKind::Probe if b.name == planner_cygnus::NAME => {
                    ("cygnus-gauges.yaml", Box::new(|t| t))
                }
                PluginKind::Probe if b.name == planner_peak::NAME => {
                    ("peak-line-scans.yaml", Box::new(|t| t))
                }
                PluginKind::Drive => (
                    "receipt-2x1-steel.yaml",
                    Box::new(|t: String| {
                        t.replace(
                            "drive:\n  plugin: sim",
                            &format!("drive:\n  plugin: {}", b.name),
                        )
                    }),
                ),
                PluginKind::Probe => (
                    "receipt-2x1-steel.yaml",
                    Box::new(|t: String| {
                        t.replace("plugin: sim-ut", &format!("plugin: {}", b.name))
                    }),
                ),
            };
            let m = mission(edit, file);
            match super::build(&m) {
                Ok(backends) => {
                    let name = match b.kind {
                        PluginKind::Localizer => backends.localizer.name().to_string(),
                        PluginKind::FrameSource => backends.source.name().to_string(),
                        PluginKind::Drive => backends.drive.name().to_string(),
                        PluginKind::Probe => backends.probe.name().to_string(),
                    };
                    assert_eq!(name, b.name, "{:?} {}", b.kind, b.name);
                }
                // A camera this build cannot open says so; it is not looked for as a library.
                Err(e) if b.name == planner_realsense::NAME => {
                    let e = e.to_string();
                    assert!(
                        e.contains("realsense") && !e.contains("PLANNER_PLUGIN_PATH"),
                        "{e}"
                    );
                }
                Err(e) => panic!("{:?} {}: {e}", b.kind, b.name),
            }
        }
    }

    /// The simulator's back ends and the built-in localizer run on the loop's thread; a CAN
    /// drive and an instrument's simulator, which talk over a bus or a port, each on its own.
    #[test]
    fn only_back_ends_that_are_computation_run_on_the_loops_thread() {
        let inline = |b: &super::Backends| {
            [
                b.source.isolated().is_none(),
                b.localizer.isolated().is_none(),
                b.drive.isolated().is_none(),
                b.probe.isolated().is_none(),
            ]
        };
        let b = super::build(&mission(|t| t, "receipt-2x1-steel.yaml")).unwrap();
        assert_eq!(inline(&b), [true; 4]);
        let b = super::build(&mission(|t| t, "scorpion2-cia402.yaml")).unwrap();
        assert_eq!(inline(&b), [true, true, false, true]);
        let b = super::build(&mission(|t| t, "peak-line-scans.yaml")).unwrap();
        assert_eq!(inline(&b), [true, true, true, false]);
    }

    fn mission(edit: impl Fn(String) -> String, name: &str) -> planner_mission::model::Mission {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions");
        let text = edit(std::fs::read_to_string(root.join(name)).unwrap());
        planner_mission::load_str(&text, &root.join(name)).unwrap()
    }

    /// A CAN drive or a live camera run at the wall clock's pace, never at simulated speed.
    #[test]
    fn hardware_back_ends_keep_real_time() {
        assert!(!needs_real_time(&mission(|t| t, "receipt-2x1-steel.yaml")));
        assert!(!needs_real_time(&mission(|t| t, "scorpion2-cia402.yaml")));
        let on_can0 = mission(
            |t| t.replace("interface: sim", "interface: can0"),
            "scorpion2-cia402.yaml",
        );
        assert!(needs_real_time(&on_can0));
        assert!(!needs_real_time(&mission(|t| t, "cygnus-gauges.yaml")));
        let on_tty = mission(
            |t| t.replace("port: sim", "port: /dev/ttyUSB0"),
            "cygnus-gauges.yaml",
        );
        assert!(needs_real_time(&on_tty));
        assert!(!needs_real_time(&mission(|t| t, "peak-line-scans.yaml")));
        let on_lan = mission(
            |t| t.replace("address: sim", "address: 10.1.1.2:1067"),
            "peak-line-scans.yaml",
        );
        assert!(needs_real_time(&on_lan));
        let camera =
            |t: String| t.replace("localization:\n", "localization:\n  source: realsense\n");
        let live = mission(camera, "receipt-2x1-steel.yaml");
        assert!(needs_real_time(&live));
    }
}
