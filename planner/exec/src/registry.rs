//! The built-in back ends, listed once: name, kind, documentation and the JSON Schema of their
//! settings. The executor builds them by these names (`backends`), `planner plugins` lists and
//! describes them from here, and a library is looked for only under a name that is not one.

use planner_sdk::abi::PluginKind;

/// A built-in back end.
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    /// Its name in missions.
    pub name: &'static str,
    /// What it implements.
    pub kind: PluginKind,
    /// What it does, for `planner plugins info`.
    pub docs: &'static str,
    /// The JSON Schema of its settings.
    pub schema: fn() -> String,
}

fn schema_of<T: schemars::JsonSchema>() -> String {
    serde_json::to_string_pretty(&schemars::schema_for!(T)).expect("a schema serialises")
}

fn no_settings() -> String {
    r#"{"type": "object", "additionalProperties": false}"#.into()
}

/// The simulator's drive.
pub const SIM_DRIVE: &str = "sim";
/// The simulator's camera.
pub const SIM_CAMERA: &str = "sim";
/// The simulator's probe.
pub const SIM_PROBE: &str = "sim-ut";

/// Every built-in back end.
pub const BUILTINS: &[Builtin] = &[
    Builtin {
        name: planner_depth_edge::NAME,
        kind: PluginKind::Localizer,
        docs: "Depth-edge localization: distance and skew to the parallel plate edge and distance to the edge ahead from one depth frame; robust mode (default) or the paper's raster.",
        schema: schema_of::<planner_depth_edge::Config>,
    },
    Builtin {
        name: SIM_CAMERA,
        kind: PluginKind::FrameSource,
        docs: "The simulator's depth camera: frames rendered from the simulated plate with the noise profile of the mission's `simulation` section.",
        schema: no_settings,
    },
    Builtin {
        name: planner_realsense::NAME,
        kind: PluginKind::FrameSource,
        docs: "Depth frames from an Intel RealSense D435/D435i, live (by serial or the first found) or a .bag playback, with the SDK's post-processing blocks; intrinsics from the device. Named in localization.source as realsense or {realsense: {...}}; the camera needs a build with --features realsense.",
        schema: schema_of::<planner_realsense::RealsenseConfig>,
    },
    Builtin {
        name: SIM_DRIVE,
        kind: PluginKind::Drive,
        docs: "The simulator's 4-wheel differential drive (world set in the mission's `simulation` section).",
        schema: no_settings,
    },
    Builtin {
        name: planner_scorpion2_can::NAME,
        kind: PluginKind::Drive,
        docs: "The Scorpion 2 (or any two-sided crawler) over SocketCAN: profile cia402 (CANopen drives in profile velocity mode) or frame-map (frames described signal by signal); heartbeats both ways, command deadline, latched faults, quick stop; interface sim for simulated drives.",
        schema: schema_of::<planner_scorpion2_can::Config>,
    },
    Builtin {
        name: SIM_PROBE,
        kind: PluginKind::Probe,
        docs: "The simulator's ultrasonic probe: spot thickness and line-scan indications over the world's flaws.",
        schema: no_settings,
    },
    Builtin {
        name: planner_cygnus::NAME,
        kind: PluginKind::Probe,
        docs: "A Cygnus ROV / Mark 2+ thickness gauge on its RS-422 serial stream (a USB-RS-422 adapter's tty): spot gauges only, each the median of the readings during the dwell (scaled from 6400 m/s to the plate's material), rejected when too few are valid or they scatter; a silent line stops the run. port: sim for a simulated gauge on a pseudo-terminal.",
        schema: schema_of::<planner_cygnus::Config>,
    },
    Builtin {
        name: planner_peak::NAME,
        kind: PluginKind::Probe,
        docs: "A Peak NDT MicroPulse (MP5PA, MP6, LTPA) over TCP for line scans: the set-up from a .mps file and the mission, an A-scan fired per sample and gated into back-wall amplitude and thickness and the largest echo between front and back wall, loss of coupling as a sample without data; timeouts, a dropped link, malformed messages and instrument errors are latched faults. address: sim for a simulated instrument on 127.0.0.1.",
        schema: schema_of::<planner_peak::Config>,
    },
];

/// The built-in of `kind` called `name`.
pub fn builtin(kind: PluginKind, name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.kind == kind && b.name == name)
}

/// The built-ins of `kind`, by name, for messages (`sim, scorpion2-can`).
pub fn names(kind: PluginKind) -> String {
    BUILTINS
        .iter()
        .filter(|b| b.kind == kind)
        .map(|b| b.name)
        .collect::<Vec<_>>()
        .join(", ")
}
