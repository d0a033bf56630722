//! Plugins as shared libraries: the built-in depth-edge localizer gives the same results linked
//! in and loaded as a `.so`; the example plugin drives a whole simulated run from its library;
//! and every way a plugin can break gets its own clear error (the `faulty` fixture).
//!
//! The plugin libraries are workspace members, but `cargo test` does not link `cdylib`s: the
//! first test to need them builds them with cargo into the same target folder and profile.

use crate::common::{root, summary};

use planner_depth_edge::DepthEdge;
use planner_plugin_host::{HostError, LibDrive, LibLocalizer, Library};
use planner_scene::{Renderer, paper_plate, placements, profile, reference_mount};
use planner_sdk::{
    DepthFrame, Drive, DriveStatus, EdgeSide, Intrinsics, Localization, LocalizationContext,
    Localizer, WheelSpeeds,
};
use std::sync::Mutex;

/// Turns on the fixture's descriptor (see `Fixture`).
static FIXTURE: Mutex<()> = Mutex::new(());
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `target/<profile>`, where cargo puts the workspace's libraries.
fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().to_path_buf()
}

/// Builds the workspace's plugin libraries once per test binary.
fn ensure_built() {
    static BUILT: std::sync::OnceLock<()> = std::sync::OnceLock::new();
    BUILT.get_or_init(|| {
        let target = lib_dir().parent().unwrap().to_path_buf();
        let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        cargo
            .args(["build", "--quiet"])
            .current_dir(root())
            .env("CARGO_TARGET_DIR", &target);
        for p in [
            "planner-depth-edge-so",
            "planner-median-edge",
            "planner-png-replay",
            "planner-faulty-plugin",
        ] {
            cargo.args(["-p", p]);
        }
        if lib_dir().file_name().is_some_and(|n| n == "release") {
            cargo.arg("--release");
        }
        let o = cargo.output().expect("cargo runs");
        assert!(
            o.status.success(),
            "building the plugin libraries failed:\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
    });
}

fn lib(name: &str) -> PathBuf {
    ensure_built();
    let p = lib_dir().join(format!("lib{name}.so"));
    assert!(p.is_file(), "{} was not built", p.display());
    p
}

#[test]
fn depth_edge_linked_in_and_loaded_as_a_library_agree_exactly() {
    let scene = paper_plate();
    let mount = reference_mount();
    let k = Intrinsics::D435_848X480;
    let library = Library::open(&lib("depth_edge")).unwrap();
    assert_eq!(library.name, "depth-edge");
    let mut loaded = LibLocalizer::new(&library, r#"{"mode": "robust"}"#).unwrap();
    let mut linked = DepthEdge::from_config_json(r#"{"mode": "robust"}"#).unwrap();
    let mut r = Renderer::new(3);
    let mut data = Vec::new();
    let mut previous = None;
    for (i, p) in placements(&scene, &mount, k, EdgeSide::Right, 7, 8)
        .iter()
        .enumerate()
    {
        let profile = if i == 7 {
            profile::by_name("aluminium-218lux")
        } else {
            profile::by_name("steel-240lux")
        };
        r.render(&scene, &p.shot, &profile.unwrap(), &mut data);
        let frame = DepthFrame {
            data: &data,
            intrinsics: &k,
            time_s: i as f64,
        };
        let ctx = LocalizationContext {
            mount: &mount,
            plate_thickness: scene.thickness,
            edge_side: EdgeSide::Right,
            raster_start: None,
            previous: previous.as_ref(),
        };
        let a = linked.localize(&frame, &ctx).unwrap();
        let b = loaded.localize(&frame, &ctx).unwrap();
        // ABI 1 carries no standard errors: a library's answers say none (0).
        let unsaid = |q: &mut planner_sdk::EstimateQuality| {
            q.parallel_sigma = 0.0;
            q.skew_sigma = 0.0;
        };
        let a = match a {
            Localization::Estimate(mut e) => {
                assert!(e.quality.parallel_sigma > 0.0 && e.quality.skew_sigma > 0.0);
                unsaid(&mut e.quality);
                Localization::Estimate(e)
            }
            Localization::Refused(mut r) => {
                r.quality.as_mut().map(unsaid);
                Localization::Refused(r)
            }
        };
        assert_eq!(a, b, "frame {i}");
        if let Localization::Estimate(e) = a {
            previous = Some(e);
        }
    }
}

fn example_mission(localization: &str, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("missions/receipt-2x1-steel.yaml")).unwrap();
    let start = text.find("localization:").unwrap();
    let end = text[start..].find("\ndrive:").unwrap() + start;
    let path = crate::common::base().join(format!("plugin-{name}.yaml"));
    std::fs::write(
        &path,
        format!(
            "{}localization:\n{localization}\n{}",
            &text[..start],
            &text[end..]
        ),
    )
    .unwrap();
    path
}

/// A fresh run folder for the test run `name`.
fn run_dir(name: &str) -> PathBuf {
    crate::common::scratch("plugin-run", name)
}

fn run(mission: &Path, name: &str) -> (std::process::Output, Value) {
    ensure_built();
    let out = run_dir(name);
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args([
            "run",
            mission.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ])
        .env("PLANNER_PLUGIN_PATH", lib_dir())
        .output()
        .unwrap();
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .map(|t| serde_json::from_str(&t).unwrap())
        .unwrap_or(Value::Null);
    (o, summary)
}

#[test]
fn the_example_plugin_drives_a_full_simulated_run_from_its_library() {
    // Found by name on PLANNER_PLUGIN_PATH.
    let m = example_mission("  plugin: median-edge\n  config: {window: 3}", "median");
    let (o, s) = run(&m, "median");
    assert!(
        crate::common::completed(&o),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(s["completed"], true);
    assert_eq!(s["legs_done"], s["legs_total"]);
    assert!(
        s["truth"]["cross_track_error_mm"]["mean_abs"]
            .as_f64()
            .unwrap()
            < 3.0
    );
    // A whole run's folder is hundreds of megabytes (its recording): cleared, not left behind.
    run_dir("median");
    // Its configuration errors come back with its name.
    let m = example_mission("  plugin: median-edge\n  config: {window: 4}", "median-bad");
    let (o, _) = run(&m, "median-bad");
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("median-edge")
            && e.contains("configuration rejected")
            && e.contains("window = 4"),
        "{e}"
    );
}

/// A system library that is not a plugin.
fn not_a_plugin() -> PathBuf {
    [
        "/lib/x86_64-linux-gnu/libm.so.6",
        "/usr/lib/x86_64-linux-gnu/libm.so.6",
        "/lib64/libm.so.6",
        "/usr/lib/libm.so.6",
    ]
    .iter()
    .map(PathBuf::from)
    .find(|p| p.is_file())
    .expect("a libm to load")
}

/// The faulty fixture, loaded so that a test can change what its descriptor claims. Its
/// descriptor is one per process: tests that change it take turns on `FIXTURE`.
struct Fixture {
    path: PathBuf,
    lib: libloading::Library,
}

impl Fixture {
    fn open() -> Fixture {
        let path = lib("faulty_plugin");
        // SAFETY: loading the fixture runs no initialisers of its own.
        let lib = unsafe { libloading::Library::new(&path) }.unwrap();
        Fixture { path, lib }
    }

    /// The next descriptor claims ABI `major.minor` and kind code `kind`.
    fn claim(&self, major: u32, minor: u32, kind: u32) {
        // SAFETY: the fixture exports exactly this function.
        unsafe {
            let set: libloading::Symbol<unsafe extern "C" fn(u32, u32, u32)> =
                self.lib.get(b"faulty_set_descriptor\0").unwrap();
            set(major, minor, kind)
        }
    }
}

/// Localizes one blank 848 × 480 frame (nothing in view) with `loc`.
fn localize_blank(loc: &mut dyn Localizer) -> Result<Localization, planner_sdk::PluginError> {
    let k = Intrinsics::D435_848X480;
    let data = vec![0u16; (k.width * k.height) as usize];
    let mount = reference_mount();
    let ctx = LocalizationContext {
        mount: &mount,
        plate_thickness: 0.012,
        edge_side: EdgeSide::Right,
        raster_start: None,
        previous: None,
    };
    loc.localize(
        &DepthFrame {
            data: &data,
            intrinsics: &k,
            time_s: 0.0,
        },
        &ctx,
    )
}

/// A plugin built against ABI 1.0 (a table of 1.0's layout, no size) still loads and works; what
/// 1.1 added is absent from it and said so, naming both versions; a 1.1 plugin's added methods
/// cross the boundary.
#[test]
fn abi_1_0_plugins_still_load_and_lack_only_what_1_1_added() {
    let _turn = FIXTURE.lock().unwrap_or_else(|e| e.into_inner());
    let fixture = Fixture::open();
    let path = fixture.path.clone();
    for minor in [0, 1] {
        fixture.claim(1, minor, 1);
        let l = Library::open(&path).unwrap();
        assert_eq!((l.abi.major, l.abi.minor), (1, minor));
        let mut loc = LibLocalizer::new(&l, "").unwrap();
        loc.start().unwrap();
        match localize_blank(&mut loc).unwrap() {
            Localization::Refused(r) => assert_eq!(r.reason, "the faulty fixture never localizes"),
            other => panic!("ABI 1.{minor}: {other:?}"),
        }
        let points: Vec<[f64; 3]> = loc.edge_points().iter().map(|p| [p.x, p.y, p.z]).collect();
        let expected: Vec<[f64; 3]> = if minor == 0 {
            vec![]
        } else {
            vec![[0.5, -0.2, 0.0]]
        };
        assert_eq!(points, expected, "edge points across ABI 1.{minor}");
    }
    // ABI 1.0's drive: commands cross, a fault is an error; no status, no reset, and says why.
    fixture.claim(1, 0, 2);
    let l = Library::open(&path).unwrap();
    let mut d = LibDrive::new(&l, "").unwrap();
    let e = d
        .command(WheelSpeeds::default(), 0.02)
        .unwrap_err()
        .to_string();
    assert!(e.contains("overcurrent on the left wheel"), "{e}");
    assert_eq!(d.status(), DriveStatus::Ready);
    let e = d.reset().unwrap_err().to_string();
    assert!(
        e.contains("built against plugin ABI 1.0.0, which has no drive reset")
            && e.contains("this planner speaks 1.1.0"),
        "{e}"
    );
    drop(d);
    // ABI 1.1's: the latched fault is reported by status and cleared by reset.
    fixture.claim(1, 1, 2);
    let l = Library::open(&path).unwrap();
    let mut d = LibDrive::new(&l, "").unwrap();
    assert!(d.command(WheelSpeeds::default(), 0.02).is_err());
    assert_eq!(
        d.status(),
        DriveStatus::Fault("overcurrent on the left wheel".into())
    );
    d.reset().unwrap();
    assert_eq!(d.status(), DriveStatus::Ready);
    d.command(WheelSpeeds::default(), 0.02).unwrap();
    drop(d);
    fixture.claim(1, 1, 1);
}

#[test]
fn every_broken_plugin_gets_its_own_error() {
    let err = |r: Result<std::sync::Arc<Library>, HostError>| r.err().expect("refused").to_string();
    // Missing file.
    let e = err(Library::open(Path::new("/no/such/plugin.so")));
    assert!(
        e.contains("file not found") && e.contains("/no/such/plugin.so"),
        "{e}"
    );
    // Not a plugin: a library without the entry symbol.
    let e = err(Library::open(&not_a_plugin()));
    assert!(
        e.contains("not a planner plugin") && e.contains("planner_plugin_descriptor"),
        "{e}"
    );
    // The fixture changes what its descriptor claims; the host must refuse on the version alone.
    let _turn = FIXTURE.lock().unwrap_or_else(|e| e.into_inner());
    let fixture = Fixture::open();
    let path = fixture.path.clone();
    for (major, minor, plugin) in [(2, 0, "2.0.0"), (0, 9, "0.9.0"), (1, 7, "1.7.0")] {
        fixture.claim(major, minor, 1);
        let e = err(Library::open(&path));
        assert!(
            e.contains(&format!("built for plugin ABI {plugin}"))
                && e.contains("this planner speaks 1.1.0"),
            "{e}"
        );
    }
    // Wrong kind for the slot.
    fixture.claim(1, 0, 2);
    let l = Library::open(&path).unwrap();
    let e = LibLocalizer::new(&l, "").err().unwrap().to_string();
    assert!(
        e.contains("is a drive plugin, not a localization plugin"),
        "{e}"
    );
    fixture.claim(1, 0, 1);
    let l = Library::open(&path).unwrap();
    for (config, expect) in [
        (
            r#"{"fail": "config"}"#,
            "plugin faulty: configuration rejected: unknown field `colour`",
        ),
        (r#"{"fail": "init"}"#, "plugin faulty: could not start: "),
        (
            r#"{"fail": "panic-init"}"#,
            "plugin faulty: panicked while starting: deliberate panic while starting",
        ),
    ] {
        let e = LibLocalizer::new(&l, config).err().unwrap().to_string();
        assert!(e.contains(expect), "{config}: {e}");
    }
    // A panic mid-run is an error, not an abort.
    let mut loc = LibLocalizer::new(&l, r#"{"fail": "panic-run"}"#).unwrap();
    let e = localize_blank(&mut loc).err().unwrap().to_string();
    assert!(
        e.contains("faulty panicked: deliberate panic while localizing"),
        "{e}"
    );
    drop(loc);
    // And in a run, the executor stops the crawler with the plugin's name in the summary.
    let m = example_mission(
        &format!(
            "  plugin: {}\n  config: {{fail: panic-run}}",
            path.display()
        ),
        "faulty",
    );
    let (o, s) = run(&m, "faulty");
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(s["stop"]["kind"], "plugin-fault");
    assert_eq!(s["stop"]["part"], "localizer");
    let msg = s["stop"]["message"].as_str().unwrap();
    assert!(msg.contains("faulty") && msg.contains("panicked"), "{msg}");
    // A name found nowhere says where it looked.
    let m = example_mission("  plugin: no-such-plugin", "missing");
    let (o, _) = run(&m, "missing");
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no-such-plugin") && e.contains("neither built in"),
        "{e}"
    );
}

#[test]
fn plugins_list_and_info_show_built_ins_and_libraries() {
    ensure_built();
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["plugins", "list"])
        .env("PLANNER_PLUGIN_PATH", lib_dir())
        .output()
        .unwrap();
    assert!(o.status.success());
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(
        t.lines()
            .any(|l| l.starts_with("depth-edge") && l.contains("built in")),
        "{t}"
    );
    assert!(
        t.lines().any(|l| l.starts_with("median-edge")
            && l.contains("localization")
            && l.contains("1.1.0")
            && l.contains("libmedian_edge.so")),
        "{t}"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["plugins", "info", "median-edge"])
        .env("PLANNER_PLUGIN_PATH", lib_dir())
        .output()
        .unwrap();
    assert!(o.status.success());
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(
        t.contains("rough plate surfaces") && t.contains("\"window\""),
        "{t}"
    );
    // Each setting with its type, default and description, read from the library's schema.
    assert!(
        t.lines().any(|l| l.trim_start().starts_with("window")
            && l.contains("integer")
            && l.contains("default 5")
            && l.contains("Accepted frames the median is taken over.")),
        "{t}"
    );
    // And a built-in's, from the schema of its settings' type (doc comments and defaults).
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["plugins", "info", "depth-edge"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let t = String::from_utf8_lossy(&o.stdout);
    for (name, rest) in [
        (
            "mode",
            "\"robust\" | \"paper\"  default \"robust\"  Edge extraction mode.",
        ),
        (
            "raster_start_mm",
            "number  default 270.0  Parallel edge: start of the raster",
        ),
        (
            "min_edge_points",
            "integer  default 40  Fewest edge points for an estimate.",
        ),
    ] {
        assert!(
            t.lines()
                .any(|l| l.trim_start().starts_with(name) && l.contains(rest)),
            "{name}: {t}"
        );
    }
    // Every built-in of the executor's registry is listed, with its kind.
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["plugins", "list"])
        .output()
        .unwrap();
    let t = String::from_utf8_lossy(&o.stdout);
    for b in planner_exec::registry::BUILTINS {
        assert!(
            t.lines().any(|l| l.starts_with(b.name)
                && l.contains(b.kind.name())
                && l.contains("built in")),
            "{} ({}): {t}",
            b.name,
            b.kind.name()
        );
    }
}

#[test]
fn a_frame_source_plugin_replays_frames_exactly() {
    use planner_plugin_host::LibFrameSource;
    use planner_sdk::FrameSource;
    let dir = crate::common::scratch("plugin", "frames");
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["render", "--out", dir.to_str().unwrap(), "--count", "3"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let l = Library::open(&lib("png_replay")).unwrap();
    assert_eq!(l.kind, Some(planner_sdk::abi::PluginKind::FrameSource));
    let config = format!(
        r#"{{"folder": "{}", "intrinsics": {{"width": 848, "height": 480, "fx": 426.0, "fy": 426.0, "ppx": 424.0, "ppy": 240.0, "depth_scale": 0.001}}}}"#,
        dir.display()
    );
    let mut src = LibFrameSource::new(&l, &config).unwrap();
    src.start().unwrap();
    assert_eq!(src.intrinsics(), Intrinsics::D435_848X480);
    for i in 0..3 {
        let want = planner_exec::depth_png::read(&dir.join(format!("frame-{i:03}.png"))).unwrap();
        let got = src.frame(i as f64).unwrap().expect("a frame").to_vec();
        assert_eq!(got, want.data, "frame {i}");
    }
    assert!(src.frame(3.0).unwrap().is_none(), "the folder is exhausted");
    src.stop().unwrap();
    // Its errors name it and the folder.
    let e = LibFrameSource::new(&l, r#"{"folder": "/no/such/folder", "intrinsics": {"width": 1, "height": 1, "fx": 1, "fy": 1, "ppx": 0, "ppy": 0, "depth_scale": 0.001}}"#)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("png-replay") && e.contains("/no/such/folder"),
        "{e}"
    );
    // Named in a mission, the library gets the mission's `config:`: its folder's three frames
    // are what the localizer sees, and when they run out the run stops (nothing is made up);
    // a folder that is not there is its error, by name.
    let source = |folder: &str| {
        format!(
            "  source:\n    plugin: png_replay\n    config:\n      folder: {folder}\n      intrinsics: {{width: 848, height: 480, fx: 426.0, fy: 426.0, ppx: 424.0, ppy: 240.0, depth_scale: 0.001}}"
        )
    };
    let m = example_mission(&source(dir.to_str().unwrap()), "png-source");
    let (o, s) = run(&m, "png-source");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{stderr}");
    let frames =
        s["frames"]["localized"].as_u64().unwrap() + s["frames"]["refused"].as_u64().unwrap();
    assert!(
        (1..=3).contains(&frames),
        "{frames} frames from a folder of 3: {s}"
    );
    let m = example_mission(&source("/no/such/folder"), "png-source-missing");
    let (o, _) = run(&m, "png-source-missing");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && stderr.contains("/no/such/folder") && stderr.contains("png-replay"),
        "{stderr}"
    );
}

#[test]
fn plugins_new_writes_a_skeleton_that_builds_and_loads() {
    let dir = crate::common::scratch("plugin", "skeleton");
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args([
            "plugins",
            "new",
            "skeleton-probe",
            "--kind",
            "probe",
            "--out",
            dir.to_str().unwrap(),
            "--sdk",
            root().join("plugins/sdk").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The SDK is named by version, as a stranger takes it; the checkout only as a patch.
    let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
    let by_version = format!("planner-sdk = \"{}\"", planner_sdk::VERSION);
    assert!(manifest.contains(&by_version), "{manifest}");
    assert!(
        manifest.contains("[patch.crates-io]\nplanner-sdk = { path = "),
        "{manifest}"
    );
    let plain = dir.with_extension("plain");
    let _ = std::fs::remove_dir_all(&plain);
    let o = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["plugins", "new", "plain", "--kind", "drive", "--out"])
        .arg(&plain)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = std::fs::read_to_string(plain.join("Cargo.toml")).unwrap();
    assert!(
        manifest.contains(&by_version)
            && !manifest.lines().any(|l| l.starts_with("[patch"))
            && !manifest.contains(root().to_str().unwrap()),
        "no machine's path in a skeleton made without --sdk:\n{manifest}"
    );
    let _ = std::fs::remove_dir_all(&plain);
    // Build it with the workspace's lock file and target folder, offline: every crate it needs
    // is already in the local registry from building the workspace.
    std::fs::copy(root().join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    let target = lib_dir().parent().unwrap().to_path_buf();
    let profile = lib_dir()
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo
        .args(["build", "--offline", "--quiet"])
        .current_dir(&dir)
        .env("CARGO_TARGET_DIR", &target);
    if profile == "release" {
        cargo.arg("--release");
    }
    let b = cargo.output().unwrap();
    assert!(
        b.status.success(),
        "the skeleton does not build:\n{}",
        String::from_utf8_lossy(&b.stderr)
    );
    let so = lib_dir().join("libskeleton_probe.so");
    let l = Library::open(&so).unwrap();
    assert_eq!(l.name, "skeleton-probe");
    assert_eq!(l.kind, Some(planner_sdk::abi::PluginKind::Probe));
    let mut p = planner_plugin_host::LibProbe::new(&l, "").unwrap();
    use planner_sdk::Probe;
    // The lifecycle ABI 1.1 gave the probe crosses the boundary (the skeleton's defaults).
    p.start().unwrap();
    assert_eq!(p.sample().unwrap().back_wall, 1.0);
    p.stop().unwrap();
    let e = planner_plugin_host::LibProbe::new(&l, r#"{"colour": 1}"#)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("skeleton-probe") && e.contains("unknown field"),
        "{e}"
    );
    drop(p);
    drop(l);
    let _ = std::fs::remove_file(&so);
}

/// The receipt example with the `faulty` localizer blocking for good on its third frame, and
/// the given watchdog.
fn blocking_mission(name: &str, watchdog_ms: u32) -> PathBuf {
    faulty_mission("block", name, watchdog_ms)
}

/// The receipt example with the `faulty` localizer failing in `mode`, and the given watchdog.
fn faulty_mission(mode: &str, name: &str, watchdog_ms: u32) -> PathBuf {
    let path = lib("faulty_plugin");
    let m = example_mission(
        &format!("  plugin: {}\n  config: {{fail: {mode}}}", path.display()),
        name,
    );
    let text = std::fs::read_to_string(&m).unwrap().replace(
        "safety:\n",
        &format!("safety:\n  watchdog_ms: {watchdog_ms}\n"),
    );
    std::fs::write(&m, text).unwrap();
    m
}

/// Starts `planner run MISSION --real-time` into a fresh folder.
fn spawn_run(mission: &Path, name: &str) -> (std::process::Child, PathBuf) {
    ensure_built();
    let out = run_dir(name);
    let child = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["run", mission.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["-q", "--real-time"])
        .env("PLANNER_PLUGIN_PATH", lib_dir())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    (child, out)
}

/// Waits for `child` at most `limit`; a process that hangs is killed and fails the test.
fn wait_at_most(child: &mut std::process::Child, limit: std::time::Duration) -> i32 {
    let t = std::time::Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s.code().unwrap_or(-1);
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            panic!("planner still running after {limit:?}: it hangs");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Run time of the last row of `track.csv`, s.
fn last_tick(out: &Path) -> f64 {
    let track = std::fs::read_to_string(out.join("track.csv")).unwrap();
    let last = track.lines().last().unwrap();
    last.split(',').next().unwrap().parse().unwrap()
}

/// A library stuck in a call held the process for good with the crawler driving. Now the call
/// has a deadline: the run stops within two watchdogs of the last tick, names the call and the
/// plugin, keeps its records and exits, the stuck thread abandoned.
#[test]
fn a_plugin_call_that_never_returns_is_stopped_within_twice_the_watchdog() {
    let m = blocking_mission("block-watchdog", 1000);
    let (mut child, out) = spawn_run(&m, "block-watchdog");
    let code = wait_at_most(&mut child, std::time::Duration::from_secs(60));
    assert_eq!(code, 4);
    let s = summary(&out);
    assert_eq!(s["stop"]["kind"], "watchdog", "{}", s["stop"]);
    assert_eq!(s["stop"]["part"], "localizer");
    let msg = s["stop"]["message"].as_str().unwrap();
    assert!(
        msg.contains("localizer faulty: localize did not return within 1000 ms"),
        "{msg}"
    );
    let stopped = s["stop"]["time_s"].as_f64().unwrap();
    // The stuck tick starts 0.1 s after the last recorded one and its call is given 1 s.
    let late = stopped - last_tick(&out);
    eprintln!("stopped {late:.3} s after the last tick");
    assert!(
        late > 1.0 && late <= 2.0,
        "stopped {late:.3} s after the last tick"
    );
    assert!(out.join("report.html").is_file() && out.join("run.mcap").is_file());
}

/// Ctrl-C and SIGTERM reach the run while a plugin call is stuck, long before its deadline:
/// the drive is stopped, the run ends as an e-stop naming the signal, the records are closed.
#[test]
fn ctrl_c_and_sigterm_are_answered_while_a_plugin_call_is_stuck() {
    for (signal, name) in [("-INT", "SIGINT (Ctrl-C)"), ("-TERM", "SIGTERM")] {
        let m = blocking_mission(&format!("block{signal}"), 5000);
        let (mut child, out) = spawn_run(&m, &format!("block{signal}"));
        // The third frame is taken within the first second; give the call time to be stuck.
        std::thread::sleep(std::time::Duration::from_millis(1500));
        assert!(
            child.try_wait().unwrap().is_none(),
            "ended before the signal"
        );
        let sent = std::time::Instant::now();
        let kill = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let code = wait_at_most(&mut child, std::time::Duration::from_secs(30));
        let answered = sent.elapsed();
        assert_eq!(code, 4);
        assert!(
            answered < std::time::Duration::from_secs(3),
            "{signal} answered after {answered:?}, the watchdog is 5 s"
        );
        let s = summary(&out);
        assert_eq!(s["stop"]["kind"], "e-stop", "{}", s["stop"]);
        assert_eq!(s["stop"]["message"], format!("{name} received"));
        let log = std::fs::read_to_string(out.join("log.txt")).unwrap();
        assert!(log.contains("STOP (e-stop)"), "{log}");
        assert!(out.join("report.html").is_file());
    }
}

/// A mission may load libraries only from PLANNER_PLUGIN_PATH: a path elsewhere (a library is
/// code, and its initialisers run on loading) is refused before it is opened, unless the user
/// passes --allow-plugin-path.
#[test]
fn a_mission_loads_libraries_only_from_the_plugin_path_unless_allowed() {
    let path = lib("median_edge");
    let m = example_mission(
        &format!(
            "  plugin: {}\n  config: {{window: 5, depth_edge: {{mode: robust}}}}",
            path.display()
        ),
        "untrusted",
    );
    // Loaded, it has only to start: the simulated drive falls silent after a second.
    let text = std::fs::read_to_string(&m).unwrap();
    std::fs::write(
        &m,
        text.replace("simulation:\n", "simulation:\n  drive_silent_after_s: 1\n"),
    )
    .unwrap();
    let out = run_dir("untrusted");
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_planner"))
            .args([
                "run",
                m.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "-q",
            ])
            .args(extra)
            .env_remove("PLANNER_PLUGIN_PATH")
            .output()
            .unwrap()
    };
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("only from the folders on PLANNER_PLUGIN_PATH")
            && e.contains("--allow-plugin-path"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&out);
    let o = run(&["--allow-plugin-path"]);
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&out);
    assert_eq!(s["stop"]["kind"], "drive-fault", "{}", s["stop"]);
}

/// Simulated ticks took their deadlines from the wall clock, so a loaded machine stopped a
/// seeded run ("control loop took 860 ms"). A localizer taking 700 ms a frame against a 500 ms
/// watchdog: in simulation the run goes on (its clock is its own) and ends as the fixture's
/// refusals make it end; on the wall clock the same call is a watchdog stop.
#[test]
fn deadlines_are_on_the_runs_clock_in_simulation_and_on_the_wall_on_hardware() {
    let m = faulty_mission("slow", "slow-sim", 500);
    let (o, s) = run(&m, "slow-sim");
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(s["stop"]["kind"], "localization-lost", "{}", s["stop"]);
    let m = faulty_mission("slow", "slow-wall", 500);
    let (mut child, out) = spawn_run(&m, "slow-wall");
    assert_eq!(
        wait_at_most(&mut child, std::time::Duration::from_secs(60)),
        4
    );
    let s = summary(&out);
    assert_eq!(s["stop"]["kind"], "watchdog", "{}", s["stop"]);
    let msg = s["stop"]["message"].as_str().unwrap();
    assert!(
        msg.contains("localize did not return within 500 ms"),
        "{msg}"
    );
}
