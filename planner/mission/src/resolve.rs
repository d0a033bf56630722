//! From the mission file as written to the resolved mission: defaults, preset parameters, SI
//! units, and every static check, each failure located in the file.

use super::check::{Checker, fmt};
use super::file::{self, BodyDirection, GridOrigin, MissionFile, PatternFile, Preset};
use super::model::*;
use crate::scope::standard_scope;
use planner_sdk::beam::Beam;
use planner_sdk::math::mm;
use planner_sdk::{CameraMount, Intrinsics, PlateEdge, Pose2, Travel};

/// Resolves a parsed mission. `stem` names the mission when the file does not.
pub fn resolve(raw: &MissionFile, stem: &str, c: &mut Checker<'_>) -> Option<Mission> {
    let plate = plate(&raw.plate, c);
    let crawler = crawler(raw.crawler.clone().unwrap_or_default(), c);
    let probe = probe(raw.probe.clone().unwrap_or_default(), &plate, c);
    let pattern = pattern(&raw.pattern, &plate, &probe, c);
    let mut localization = localization(raw.localization.clone().unwrap_or_default(), c);
    bleed_into_localizer(&crawler.camera, &mut localization.plugin);
    let drive = plugin_ref(raw.drive.clone().unwrap_or_default(), "drive", "sim", c);
    check_can_drive(&drive, c);
    check_depth_edge(&localization.plugin, c);
    let control = control(raw.control.clone().unwrap_or_default(), &crawler, c);
    let safety = safety(raw.safety.clone().unwrap_or_default(), c);
    let start = start(&raw.start, c);
    let simulation = simulation(raw.simulation.clone().unwrap_or_default(), &plate, c);
    let acceptance = match crate::acceptance::criteria(
        &raw.acceptance.clone().unwrap_or_default(),
        &pattern.pattern,
    ) {
        Ok(a) => Some(a),
        Err(e) => {
            c.fail(&format!("acceptance.{}", e.field), Some(e.value), e.message);
            None
        }
    };
    let name = raw.name.clone().unwrap_or_else(|| stem.to_string());
    if let Err(why) = plain_file_name(&name) {
        c.fail("name", Some(format!("{name:?}")), why);
    }
    // The report's figures are only printed, but a probe of NaN MHz must not be signed; their
    // ranges are in the bounds table with every other number's.
    if let Some(r) = &raw.report {
        for (field, v) in [
            ("report.probe_frequency_mhz", r.probe_frequency_mhz),
            ("report.probe_size_mm", r.probe_size_mm),
            (
                "report.reference_sensitivity_db",
                r.reference_sensitivity_db,
            ),
            ("report.scanning_level_db", r.scanning_level_db),
        ] {
            if let Some(v) = v {
                c.finite(field, v);
            }
        }
        // The header names the probe whose beam the evaluation sized with, never another.
        for (field, v, probe_field, probe_v) in [
            (
                "report.probe_frequency_mhz",
                r.probe_frequency_mhz,
                "probe.frequency_mhz",
                probe.beam.frequency / 1e6,
            ),
            (
                "report.probe_size_mm",
                r.probe_size_mm,
                "probe.element_mm",
                probe.beam.element_along * 1e3,
            ),
        ] {
            if let Some(v) = v.filter(|v| (v - probe_v).abs() > 1e-9) {
                c.fail(
                    field,
                    Some(fmt(v)),
                    format!(
                        "differs from {probe_field} ({}): the report names the probe the indications were sized with; leave it out and the probe's is printed",
                        fmt(probe_v)
                    ),
                );
            }
        }
    }
    if !c.is_clean() {
        return None;
    }
    let mut report = raw.report.clone().unwrap_or_default();
    report.probe_frequency_mhz = Some(probe.beam.frequency / 1e6);
    report.probe_size_mm = Some(probe.beam.element_along * 1e3);
    let mission = Mission {
        name,
        dir: None,
        description: raw.description.clone(),
        plate,
        pattern,
        crawler,
        localization,
        drive,
        probe,
        control,
        safety,
        start,
        simulation,
        acceptance: acceptance?,
        report,
        recording: raw.recording.clone().unwrap_or_default(),
    };
    cross_checks(&mission, c);
    c.is_clean().then_some(mission)
}

fn plate(p: &file::PlateFile, c: &mut Checker<'_>) -> Plate {
    if p.id.trim().is_empty() {
        c.fail("plate.id", Some("\"\"".into()), "must name the plate");
    }
    let length = c.positive("plate.length_mm", p.length_mm, "mm");
    let width = c.positive("plate.width_mm", p.width_mm, "mm");
    let thickness = c.positive("plate.thickness_mm", p.thickness_mm, "mm");
    if width > length {
        c.fail(
            "plate.width_mm",
            Some(fmt(width)),
            format!(
                "must not exceed length_mm ({}): X runs along the plate's length",
                fmt(length)
            ),
        );
    }
    Plate {
        id: p.id.clone(),
        length: mm(length),
        width: mm(width),
        thickness: mm(thickness),
        material: p.material,
        grade: p.grade.clone(),
        heat_number: p.heat_number.clone(),
        datum: p.datum_corner.unwrap_or_default(),
    }
}

fn crawler(f: file::CrawlerFile, c: &mut Checker<'_>) -> Crawler {
    let length = c.positive(
        "crawler.footprint_length_mm",
        f.footprint_length_mm.unwrap_or(280.0),
        "mm",
    );
    let width = c.positive(
        "crawler.footprint_width_mm",
        f.footprint_width_mm.unwrap_or(220.0),
        "mm",
    );
    let track = c.positive(
        "crawler.track_width_mm",
        f.track_width_mm.unwrap_or(200.0),
        "mm",
    );
    if track > width {
        c.fail(
            "crawler.track_width_mm",
            Some(fmt(track)),
            format!("must not exceed footprint_width_mm ({})", fmt(width)),
        );
    }
    let wheel = c.positive(
        "crawler.wheel_radius_mm",
        f.wheel_radius_mm.unwrap_or(30.0),
        "mm",
    );
    let counts = f.encoder_counts_per_rev.unwrap_or(1024);
    if counts == 0 {
        c.fail(
            "crawler.encoder_counts_per_rev",
            Some("0".into()),
            "must be at least 1",
        );
    }
    let max_speed = c.positive(
        "crawler.max_speed_mm_s",
        f.max_speed_mm_s.unwrap_or(100.0),
        "mm/s",
    );
    let default_camera = f.camera.is_none();
    let cam = f.camera.unwrap_or_default();
    let intrinsics = match cam.intrinsics {
        None => Intrinsics::D435_848X480,
        Some(k) => intrinsics(&k, "crawler.camera.intrinsics", c),
    };
    let m = cam.mount.unwrap_or(file::MountFile {
        x_mm: 50.0,
        y_mm: 0.0,
        z_mm: 300.0,
        pitch_deg: 30.0,
        roll_deg: None,
        yaw_deg: None,
    });
    let p = "crawler.camera.mount";
    let x = c.finite(&format!("{p}.x_mm"), m.x_mm);
    let y = c.finite(&format!("{p}.y_mm"), m.y_mm);
    let z = c.positive(&format!("{p}.z_mm"), m.z_mm, "mm above the plate");
    let pitch = c.within(
        &format!("{p}.pitch_deg"),
        m.pitch_deg,
        (0.0, false),
        (90.0, false),
        "degrees (the camera must look down at the plate)",
    );
    let roll = c.within(
        &format!("{p}.roll_deg"),
        m.roll_deg.unwrap_or(0.0),
        (-45.0, true),
        (45.0, true),
        "degrees",
    );
    let yaw = c.within(
        &format!("{p}.yaw_deg"),
        m.yaw_deg.unwrap_or(0.0),
        (-90.0, true),
        (90.0, true),
        "degrees",
    );
    let max_range = c.positive(
        "crawler.camera.max_range_mm",
        cam.max_range_mm.unwrap_or(2000.0),
        "mm",
    );
    if f.outline_mm.len() > 64 {
        c.fail(
            "crawler.outline_mm",
            Some(format!("{} points", f.outline_mm.len())),
            "must have at most 64 points",
        );
    }
    let outline = f
        .outline_mm
        .iter()
        .take(64)
        .enumerate()
        .map(|(i, [x, y])| {
            let at = |axis: usize| format!("crawler.outline_mm[{i}][{axis}]");
            let x = c.within(
                &at(0),
                *x,
                (-3000.0, true),
                (3000.0, true),
                "mm (on the crawler)",
            );
            let y = c.within(
                &at(1),
                *y,
                (-3000.0, true),
                (3000.0, true),
                "mm (on the crawler)",
            );
            planner_sdk::math::Point2::new(mm(x), mm(y))
        })
        .collect();
    Crawler {
        outline,
        model: f.model.unwrap_or_else(|| "scorpion-2".into()),
        footprint_length: mm(length),
        footprint_width: mm(width),
        track_width: mm(track),
        wheel_radius: mm(wheel),
        encoder_counts_per_rev: counts,
        max_speed: mm(max_speed),
        camera: Camera {
            intrinsics,
            mount: CameraMount {
                position: planner_sdk::math::Point3::new(mm(x), mm(y), mm(z)),
                yaw: yaw.to_radians(),
                pitch: pitch.to_radians(),
                roll: roll.to_radians(),
            },
            max_range: mm(max_range),
            edge_bleed: edge_bleed(cam.edge_bleed, default_camera, c),
        },
    }
}

/// The camera's bleed: the mission's, else (no camera given: the reference crawler's) the
/// reference camera's calibration, else none.
fn edge_bleed(
    b: Option<planner_depth_edge::EdgeBleed>,
    default_camera: bool,
    c: &mut Checker<'_>,
) -> planner_depth_edge::EdgeBleed {
    let b = b.unwrap_or(if default_camera {
        planner_depth_edge::bleed::REFERENCE
    } else {
        Default::default()
    });
    if let Err(message) = b.check() {
        c.fail("crawler.camera.edge_bleed", None, message);
    }
    b
}

/// Checks intrinsics in the RealSense shape; `at` is the field path of the block.
pub fn intrinsics(k: &file::IntrinsicsFile, at: &str, c: &mut Checker<'_>) -> Intrinsics {
    for (side, v) in [("width", k.width), ("height", k.height)] {
        if v > super::bounds::MAX_IMAGE_SIDE {
            c.fail(
                &format!("{at}.{side}"),
                Some(v.to_string()),
                format!(
                    "must be at most {} pixels (a depth camera's image)",
                    super::bounds::MAX_IMAGE_SIDE
                ),
            );
        }
    }
    if k.width == 0 {
        c.fail(
            &format!("{at}.width"),
            Some("0".into()),
            "must be at least 1 pixel",
        );
    }
    if k.height == 0 {
        c.fail(
            &format!("{at}.height"),
            Some("0".into()),
            "must be at least 1 pixel",
        );
    }
    let fx = c.positive(&format!("{at}.fx"), k.fx, "pixels");
    let fy = c.positive(&format!("{at}.fy"), k.fy, "pixels");
    let ppx = c.within(
        &format!("{at}.ppx"),
        k.ppx,
        (0.0, true),
        (k.width as f64, true),
        "pixels (on the image)",
    );
    let ppy = c.within(
        &format!("{at}.ppy"),
        k.ppy,
        (0.0, true),
        (k.height as f64, true),
        "pixels (on the image)",
    );
    let depth_scale = c.positive(
        &format!("{at}.depth_scale"),
        k.depth_scale.unwrap_or(0.001),
        "metres per unit",
    );
    Intrinsics {
        width: k.width,
        height: k.height,
        fx,
        fy,
        ppx,
        ppy,
        depth_scale,
    }
}

fn probe(f: file::ProbeFile, plate: &Plate, c: &mut Checker<'_>) -> Probe {
    let frequency = c.positive(
        "probe.frequency_mhz",
        f.frequency_mhz.unwrap_or(2.25),
        "MHz",
    );
    let element = c.positive("probe.element_mm", f.element_mm.unwrap_or(25.0), "mm");
    let focal_depth = f
        .focal_depth_mm
        .map(|d| mm(c.positive("probe.focal_depth_mm", d, "mm")));
    let beam = Beam {
        velocity: plate.material.longitudinal_velocity(),
        ..Beam::round(frequency * 1e6, mm(element), focal_depth)
    };
    // The strip a pass covers is what its beam sees at every depth of the plate: wider, and a
    // flaw in the strip's margin could pass unseen while the coverage counts it scanned.
    let strip_mm = (beam.strip_width(plate.thickness) * 1000.0)
        .floor()
        .max(1.0);
    let footprint = match f.footprint_width_mm {
        Some(w) => {
            let w = c.positive("probe.footprint_width_mm", w, "mm");
            if w > strip_mm {
                c.fail(
                    "probe.footprint_width_mm",
                    Some(fmt(w)),
                    format!(
                        "is wider than the beam covers through the plate: a {} MHz, {} mm probe's −6 dB beam is {} mm wide at its narrowest in {} mm of {}; at most {}",
                        fmt(frequency),
                        fmt(element),
                        fmt(strip_mm),
                        fmt(plate.thickness * 1000.0),
                        plate.material.name(),
                        fmt(strip_mm)
                    ),
                );
            }
            w
        }
        None => strip_mm,
    };
    let index = match f.follow_up_index_mm {
        Some(i) => {
            let i = c.positive("probe.follow_up_index_mm", i, "mm");
            if i > footprint / 2.0 {
                c.fail(
                    "probe.follow_up_index_mm",
                    Some(fmt(i)),
                    format!(
                        "must be at most half the strip ({} mm): 6 dB drop sizing across the lines needs two lines within the beam",
                        fmt(footprint / 2.0)
                    ),
                );
            }
            i
        }
        None => (footprint / 2.0).min(15.0),
    };
    let gate = c.positive(
        "probe.gate_percent",
        f.gate_percent.unwrap_or(5.0),
        "percent",
    );
    let x = c.finite("probe.x_mm", f.x_mm.unwrap_or(0.0));
    let y = c.finite("probe.y_mm", f.y_mm.unwrap_or(0.0));
    let dwell = c.non_negative(
        "probe.gauge_dwell_s",
        f.gauge_dwell_s.unwrap_or(3.0),
        "seconds",
    );
    Probe {
        plugin: plugin_ref(
            file::PluginFile {
                plugin: f.plugin,
                config: f.config,
            },
            "probe",
            "sim-ut",
            c,
        ),
        footprint_width: mm(footprint),
        beam,
        follow_up_index: mm(index),
        gate: gate / 100.0,
        x: mm(x),
        y: mm(y),
        gauge_dwell: dwell,
    }
}

fn plugin_ref(f: file::PluginFile, slot: &str, default: &str, c: &mut Checker<'_>) -> PluginRef {
    let plugin = f.plugin.unwrap_or_else(|| default.to_string());
    if plugin.trim().is_empty() {
        c.fail(
            &format!("{slot}.plugin"),
            Some("\"\"".into()),
            "must name a built-in plugin or a plugin library path",
        );
    }
    let config = f.config.unwrap_or(serde_json::Value::Null);
    if !(config.is_object() || config.is_null()) {
        c.fail(
            &format!("{slot}.config"),
            Some(config.to_string()),
            "must be a map of the plugin's settings",
        );
    }
    PluginRef { plugin, config }
}

/// The CAN drive's settings are checked with the mission, so that a wrong node id or an
/// overlapping signal is reported at its line before anything is powered.
fn check_can_drive(drive: &PluginRef, c: &mut Checker<'_>) {
    if drive.plugin != planner_scorpion2_can::NAME {
        return;
    }
    if let Err(e) = planner_scorpion2_can::Config::from_json(&drive.config.to_string()) {
        // Messages of the form `path.to.field: what` name the field inside the config map.
        match e.split_once(": ") {
            Some((path, what))
                if !path.is_empty()
                    && path
                        .chars()
                        .all(|ch| ch.is_ascii_alphanumeric() || "._[]".contains(ch)) =>
            {
                c.fail(&format!("drive.config.{path}"), None, what)
            }
            _ => c.fail("drive.config", None, e),
        }
    }
}

/// The camera's measured edge bleed is a setting of the built-in localizer: handed to it unless
/// the mission's `localization.config` gives its own.
fn bleed_into_localizer(camera: &Camera, localizer: &mut PluginRef) {
    if localizer.plugin != planner_depth_edge::NAME || camera.edge_bleed == Default::default() {
        return;
    }
    let bleed = serde_json::to_value(camera.edge_bleed).unwrap_or_default();
    match &mut localizer.config {
        serde_json::Value::Object(map) => {
            map.entry("edge_bleed").or_insert(bleed);
        }
        v @ serde_json::Value::Null => *v = serde_json::json!({ "edge_bleed": bleed }),
        _ => {}
    }
}

/// The built-in localizer's settings are checked with the mission, so that a misspelt or
/// unknown setting is reported at its line rather than when the run starts.
fn check_depth_edge(localizer: &PluginRef, c: &mut Checker<'_>) {
    if localizer.plugin != planner_depth_edge::NAME || localizer.config.is_null() {
        return;
    }
    if let Err(e) = serde_json::from_value::<planner_depth_edge::Config>(localizer.config.clone()) {
        // serde's position is in the map re-written as JSON, not in the mission file.
        let what = e.to_string();
        let what = what.split(" at line ").next().unwrap_or(&what).to_string();
        c.fail("localization.config", None, what);
    }
}

fn localization(f: file::LocalizationFile, c: &mut Checker<'_>) -> LocalizationSpec {
    let raster_start = c.positive(
        "localization.raster_start_mm",
        f.raster_start_mm.unwrap_or(270.0),
        "mm",
    );
    let raster_length = c.positive(
        "localization.raster_length_mm",
        f.raster_length_mm.unwrap_or(600.0),
        "mm",
    );
    let reach = f
        .reach_mm
        .map(|r| mm(c.positive("localization.reach_mm", r, "mm")));
    let source = match f.source.clone() {
        None => SourceSpec::Sim,
        Some(file::SourceFile::Named(n)) if n == "sim" => SourceSpec::Sim,
        Some(file::SourceFile::Named(n)) if n == planner_realsense::NAME => {
            SourceSpec::Realsense(planner_realsense::RealsenseConfig::default())
        }
        Some(file::SourceFile::Named(n) | file::SourceFile::Plugin { plugin: n, .. })
            if n.trim().is_empty() =>
        {
            c.fail(
                "localization.source",
                Some("\"\"".into()),
                "must be sim, realsense, {realsense: {...}}, a frame-source plugin library, or \
                 {plugin: LIBRARY, config: {...}}",
            );
            SourceSpec::Sim
        }
        Some(file::SourceFile::Named(n)) => SourceSpec::Library {
            name: n,
            config: serde_json::Value::Null,
        },
        Some(file::SourceFile::Plugin { plugin, config }) => SourceSpec::Library {
            name: plugin,
            config: config.unwrap_or(serde_json::Value::Null),
        },
        Some(file::SourceFile::Realsense { realsense }) => SourceSpec::Realsense(realsense),
    };
    let dr = c.non_negative(
        "localization.max_dead_reckoning_mm",
        f.max_dead_reckoning_mm.unwrap_or(1000.0),
        "mm",
    );
    LocalizationSpec {
        plugin: plugin_ref(
            file::PluginFile {
                plugin: f.plugin,
                config: f.config,
            },
            "localization",
            "depth-edge",
            c,
        ),
        source,
        raster_start: mm(raster_start),
        raster_length: mm(raster_length),
        reach,
        max_dead_reckoning: mm(dr),
    }
}

fn control(f: file::ControlFile, crawler: &Crawler, c: &mut Checker<'_>) -> Control {
    let lookahead = c.positive(
        "control.lookahead_mm",
        f.lookahead_mm.unwrap_or(150.0),
        "mm",
    );
    let speed = c.positive(
        "control.set_speed_mm_s",
        f.set_speed_mm_s.unwrap_or(40.0),
        "mm/s",
    );
    if speed.is_finite() && mm(speed) > crawler.max_speed {
        c.fail(
            "control.set_speed_mm_s",
            Some(fmt(speed)),
            format!(
                "exceeds the crawler's max_speed_mm_s ({})",
                fmt(crawler.max_speed * 1000.0)
            ),
        );
    }
    let kp = c.non_negative(
        "control.kp_mm_s_per_deg",
        f.kp_mm_s_per_deg.unwrap_or(15.0),
        "(mm/s) per degree",
    );
    let rate = c.within(
        "control.rate_hz",
        f.rate_hz.unwrap_or(10.0),
        (0.0, false),
        (200.0, true),
        "Hz",
    );
    let settle = c.non_negative(
        "control.turn_settle_s",
        f.turn_settle_s.unwrap_or(2.0),
        "seconds",
    );
    let slip = c.within(
        "control.odometry_slip_percent",
        f.odometry_slip_percent.unwrap_or(1.0),
        (0.0, false),
        (50.0, true),
        "percent",
    );
    Control {
        odometry_slip: slip / 100.0,
        lookahead: mm(lookahead),
        set_speed: mm(speed),
        kp: mm(kp) * 180.0 / std::f64::consts::PI,
        rate_hz: rate,
        turn_settle: settle,
        fusion: f.fusion.unwrap_or(file::FusionMode::Kalman),
    }
}

fn simulation(f: file::SimulationFile, plate: &Plate, c: &mut Checker<'_>) -> Simulation {
    let profile = f.profile.unwrap_or_else(|| "steel-240lux".into());
    if profile != "exact" && planner_scene::profile::by_name(&profile).is_none() {
        c.fail(
            "simulation.profile",
            Some(profile.clone()),
            format!(
                "is not a noise profile (known: exact, {})",
                planner_scene::profile::names().join(", ")
            ),
        );
    }
    let pitch = c.within(
        "simulation.pitch_error_deg",
        f.pitch_error_deg.unwrap_or(0.5),
        (-5.0, true),
        (5.0, true),
        "degrees",
    );
    let roll = c.within(
        "simulation.roll_error_deg",
        f.roll_error_deg.unwrap_or(-0.3),
        (-5.0, true),
        (5.0, true),
        "degrees",
    );
    let offset = c.within(
        "simulation.camera_offset_error_mm",
        f.camera_offset_error_mm.unwrap_or(0.0),
        (-50.0, true),
        (50.0, true),
        "mm",
    );
    let radius = c.within(
        "simulation.edge_radius_mm",
        f.edge_radius_mm.unwrap_or(0.0),
        (0.0, true),
        (plate.thickness * 1000.0, true),
        "mm (at most the plate's thickness)",
    );
    let bow = c.within(
        "simulation.bow_mm",
        f.bow_mm.unwrap_or(0.0),
        (-100.0, true),
        (100.0, true),
        "mm",
    );
    let vibration = c.within(
        "simulation.vibration_deg",
        f.vibration_deg.unwrap_or(DEFAULT_VIBRATION_DEG),
        (0.0, true),
        (5.0, true),
        "degrees",
    );
    let mismatch = c.within(
        "simulation.motor_mismatch_percent",
        f.motor_mismatch_percent.unwrap_or(1.0),
        (-20.0, true),
        (20.0, true),
        "percent",
    );
    let slip = c.within(
        "simulation.slip_percent",
        f.slip_percent.unwrap_or(0.5),
        (0.0, true),
        (20.0, true),
        "percent",
    );
    let variation = c.non_negative(
        "simulation.thickness_variation_mm",
        f.thickness_variation_mm.unwrap_or(0.1),
        "mm",
    );
    let mut defects = Vec::new();
    for (i, d) in f.defects.unwrap_or_default().iter().enumerate() {
        let at = format!("simulation.defects[{i}]");
        let x = c.within(
            &format!("{at}.x_mm"),
            d.x_mm,
            (0.0, true),
            (plate.length * 1000.0, true),
            "mm (on the plate)",
        );
        let y = c.within(
            &format!("{at}.y_mm"),
            d.y_mm,
            (0.0, true),
            (plate.width * 1000.0, true),
            "mm (on the plate)",
        );
        let dia = c.positive(&format!("{at}.diameter_mm"), d.diameter_mm, "mm");
        let depth = c.within(
            &format!("{at}.depth_mm"),
            d.depth_mm,
            (0.0, false),
            (plate.thickness * 1000.0, false),
            "mm (inside the plate)",
        );
        defects.push(SimDefect {
            kind: d.kind,
            x: mm(x),
            y: mm(y),
            diameter: mm(dia),
            depth: mm(depth),
        });
    }
    let after = |c: &mut Checker<'_>, field: &str, v: Option<f64>| {
        v.map(|t| c.non_negative(field, t, "seconds"))
    };
    Simulation {
        seed: f.seed.unwrap_or(1),
        profile,
        pitch_error: pitch.to_radians(),
        roll_error: roll.to_radians(),
        camera_offset_error: mm(offset),
        edge_radius: mm(radius),
        bow: mm(bow),
        vibration: vibration.to_radians(),
        motor_mismatch: mismatch / 100.0,
        slip: slip / 100.0,
        thickness_variation: mm(variation),
        defects,
        blank_frames_after: after(c, "simulation.blank_frames_after_s", f.blank_frames_after_s),
        drive_silent_after: after(c, "simulation.drive_silent_after_s", f.drive_silent_after_s),
        start_unix_ns: start_unix_ns(f.start_utc.as_deref(), c),
    }
}

/// `simulation.start_utc` as Unix time, ns.
fn start_unix_ns(text: Option<&str>, c: &mut Checker<'_>) -> u64 {
    let text = text.unwrap_or(DEFAULT_SIM_START);
    match unix_ns_of(text) {
        Some(ns) => ns,
        None => {
            c.fail(
                "simulation.start_utc",
                Some(text.into()),
                "is not a UTC time YYYY-MM-DDTHH:MM:SSZ from 1970 on",
            );
            0
        }
    }
}

/// The simulated camera's shake while driving, degrees per axis and frame: fitted so that the
/// paper's own algorithm (`mode: paper`) on the calibrated steel profile gives the skew error the
/// paper measured driving (0.49° RMSE, Section IV.B) against 0.10° standing (Table 4).
pub const DEFAULT_VIBRATION_DEG: f64 = 0.23;

/// When a simulated run starts unless its mission says.
pub const DEFAULT_SIM_START: &str = "2026-01-01T00:00:00Z";

/// `YYYY-MM-DDTHH:MM:SSZ` as ns since the Unix epoch (days from the civil date by
/// H. Hinnant's algorithm).
pub fn unix_ns_of(text: &str) -> Option<u64> {
    let b = text.as_bytes();
    if b.len() != 20
        || b[4] != b'-'
        || b[7] != b'-'
        || b[10] != b'T'
        || b[13] != b':'
        || b[16] != b':'
        || b[19] != b'Z'
    {
        return None;
    }
    let num = |r: std::ops::Range<usize>| text.get(r)?.parse::<i64>().ok();
    let (y, m, d) = (num(0..4)?, num(5..7)?, num(8..10)?);
    let (hh, mm, ss) = (num(11..13)?, num(14..16)?, num(17..19)?);
    let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let days_in = [
        31,
        if leap { 29 } else { 28 },
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    if !(1..=12).contains(&m)
        || d < 1
        || d > days_in[(m - 1) as usize]
        || hh > 23
        || mm > 59
        || ss > 59
    {
        return None;
    }
    let y2 = if m <= 2 { y - 1 } else { y };
    let era = y2.div_euclid(400);
    let yoe = y2 - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    let secs = days * 86_400 + hh * 3600 + mm * 60 + ss;
    (secs >= 0).then(|| secs as u64 * 1_000_000_000)
}

fn safety(f: file::SafetyFile, c: &mut Checker<'_>) -> Safety {
    let clearance = c.non_negative(
        "safety.min_edge_clearance_mm",
        f.min_edge_clearance_mm.unwrap_or(20.0),
        "mm",
    );
    let slow = f.slow_after_refused_frames.unwrap_or(5);
    let stop = f.stop_after_refused_frames.unwrap_or(15);
    if slow == 0 {
        c.fail(
            "safety.slow_after_refused_frames",
            Some("0".into()),
            "must be at least 1",
        );
    }
    if stop < slow {
        c.fail(
            "safety.stop_after_refused_frames",
            Some(stop.to_string()),
            format!("must be at least slow_after_refused_frames ({slow})"),
        );
    }
    if stop > MAX_REFUSED_RUN {
        c.fail(
            "safety.stop_after_refused_frames",
            Some(stop.to_string()),
            format!(
                "must be at most {MAX_REFUSED_RUN} frames: past that the crawler drives blind for metres"
            ),
        );
    }
    let watchdog = c.positive("safety.watchdog_ms", f.watchdog_ms.unwrap_or(500.0), "ms");
    Safety {
        min_edge_clearance: mm(clearance),
        slow_after_refused_frames: slow,
        stop_after_refused_frames: stop,
        watchdog: watchdog / 1000.0,
    }
}

fn start(f: &file::StartFile, c: &mut Checker<'_>) -> Start {
    if let Some(corner) = f.corner
        && corner != file::Corner::SouthWest
    {
        c.fail(
            "start.corner",
            Some(format!("{corner:?}").to_lowercase()),
            "must be south-west: the plate frame's origin is the corner where the mission starts",
        );
    }
    let travel = match f.edge {
        PlateEdge::South => Travel::East,
        PlateEdge::West => Travel::North,
        other => {
            c.fail(
                "start.edge",
                Some(other.name().into()),
                "must be south (heading east) or west (heading north): the start is at the plate frame's origin corner",
            );
            Travel::East
        }
    };
    let offset = c.positive("start.offset_mm", f.offset_mm, "mm");
    let ahead = c.positive(
        "start.distance_to_edge_ahead_mm",
        f.distance_to_edge_ahead_mm,
        "mm",
    );
    let skew = c.within(
        "start.skew_deg",
        f.skew_deg.unwrap_or(0.0),
        (-45.0, true),
        (45.0, true),
        "degrees",
    );
    Start {
        edge: f.edge,
        travel,
        offset: mm(offset),
        distance_to_edge_ahead: mm(ahead),
        // Filled in by `cross_checks`, which knows the plate.
        pose: Pose2::new(0.0, 0.0, travel.heading() + skew.to_radians()),
    }
}

const RECEIPT_PARAMS: &[&str] = &["line_ratios", "edge_offset_mm", "gauge_ratios"];
const ASTM_GRID_PARAMS: &[&str] = &["spacing_mm", "origin", "edge_path_offset_mm", "standard"];
const ASTM_PATH_PARAMS: &[&str] = &["spacing_mm", "edge_path_offset_mm", "standard"];
const EN_PARAMS: &[&str] = &["edge_zone_mm", "body_spacing_mm", "body_direction"];

fn pattern(f: &PatternFile, plate: &Plate, probe: &Probe, c: &mut Checker<'_>) -> PatternSpec {
    let given: [(&str, bool); 10] = [
        ("line_ratios", f.line_ratios.is_some()),
        ("edge_offset_mm", f.edge_offset_mm.is_some()),
        ("gauge_ratios", f.gauge_ratios.is_some()),
        ("spacing_mm", f.spacing_mm.is_some()),
        ("origin", f.origin.is_some()),
        ("edge_path_offset_mm", f.edge_path_offset_mm.is_some()),
        ("standard", f.standard.is_some()),
        ("edge_zone_mm", f.edge_zone_mm.is_some()),
        ("body_spacing_mm", f.body_spacing_mm.is_some()),
        ("body_direction", f.body_direction.is_some()),
    ];
    let own = match f.preset {
        Preset::ReceiptGrid => RECEIPT_PARAMS,
        Preset::AstmA435Grid => ASTM_GRID_PARAMS,
        Preset::AstmA435Transverse | Preset::AstmA435Longitudinal => ASTM_PATH_PARAMS,
        Preset::En10160 => EN_PARAMS,
        Preset::GaugeSurvey => &[],
    };
    for (name, present) in given {
        if present && !own.contains(&name) {
            c.fail(
                &format!("pattern.{name}"),
                None,
                format!(
                    "is not a parameter of {} (its parameters: {})",
                    f.preset.name(),
                    if own.is_empty() {
                        "none of its own".to_string()
                    } else {
                        own.join(", ")
                    }
                ),
            );
        }
    }
    let half_probe = probe.footprint_width / 2.0;
    let edge_offset = |c: &mut Checker<'_>, field: &str, v: f64, max_mm: f64| {
        let lo = half_probe * 1000.0;
        c.within(
            &format!("pattern.{field}"),
            v,
            (lo, true),
            (max_mm, true),
            "mm (half the probe footprint to the limit)",
        );
        mm(v)
    };
    let t_mm = plate.thickness * 1000.0;
    let (pattern, band_default) = match f.preset {
        Preset::ReceiptGrid => {
            let line_ratios = ratios(
                c,
                "pattern.line_ratios",
                f.line_ratios
                    .clone()
                    .unwrap_or_else(|| vec![0.25, 0.5, 0.75]),
            );
            let eo = edge_offset(
                c,
                "edge_offset_mm",
                f.edge_offset_mm.unwrap_or(50.0),
                plate.width * 500.0,
            );
            let gauge_ratios = ratios(
                c,
                "pattern.gauge_ratios",
                f.gauge_ratios
                    .clone()
                    .unwrap_or_else(|| vec![0.25, 0.5, 0.75]),
            );
            (
                Pattern::ReceiptGrid {
                    line_ratios,
                    edge_offset: eo,
                    gauge_ratios,
                },
                2.0 * eo,
            )
        }
        Preset::AstmA435Grid | Preset::AstmA435Transverse | Preset::AstmA435Longitudinal => {
            let (default, max) = match f.preset {
                Preset::AstmA435Grid => (225.0, 225.0),
                Preset::AstmA435Transverse => (100.0, 100.0),
                _ => (75.0, 75.0),
            };
            let spacing = c.within(
                "pattern.spacing_mm",
                f.spacing_mm.unwrap_or(default),
                (0.0, false),
                (max, true),
                "mm (the standard's largest spacing)",
            );
            let spacing = mm(spacing);
            let epo = edge_offset(
                c,
                "edge_path_offset_mm",
                f.edge_path_offset_mm.unwrap_or(50.0),
                50.0,
            );
            let standard = f.standard.unwrap_or(file::AstmStandard::A435);
            let pattern = match f.preset {
                Preset::AstmA435Grid => Pattern::AstmA435Grid {
                    spacing,
                    origin: f.origin.unwrap_or(GridOrigin::Centre),
                    edge_path_offset: epo,
                    standard,
                },
                Preset::AstmA435Transverse => Pattern::AstmA435Transverse {
                    spacing,
                    edge_path_offset: epo,
                    standard,
                },
                _ => Pattern::AstmA435Longitudinal {
                    spacing,
                    edge_path_offset: epo,
                    standard,
                },
            };
            (pattern, 0.05)
        }
        Preset::GaugeSurvey => {
            if f.gauges.is_none() {
                c.fail(
                    "pattern.gauges",
                    None,
                    "is required for gauge-survey: the grid of spot gauges to take (spacing_mm or counts)",
                );
            }
            (Pattern::GaugeSurvey, 0.05)
        }
        Preset::En10160 => {
            let zone_default = planner_standards::scanning::en10160_edge_zone_mm(t_mm);
            let zone = c.within(
                "pattern.edge_zone_mm",
                f.edge_zone_mm.unwrap_or(zone_default),
                (half_probe * 2000.0, true),
                (plate.width * 500.0, false),
                "mm (from one probe width to half the plate width)",
            );
            let body = match f.body_spacing_mm {
                Some(s) => c.positive("pattern.body_spacing_mm", s, "mm"),
                None => {
                    c.fail(
                        "pattern.body_spacing_mm",
                        None,
                        "is required for en10160: give the body line spacing your order or procedure specifies (the standard's figure is not verified here)",
                    );
                    1.0
                }
            };
            (
                Pattern::En10160 {
                    edge_zone: mm(zone),
                    body_spacing: mm(body),
                    body_direction: f.body_direction.unwrap_or(BodyDirection::Longitudinal),
                },
                mm(zone),
            )
        }
    };
    if let Some(scope) = standard_scope(&pattern) {
        if !scope.materials.contains(&plate.material) {
            c.fail(
                "plate.material",
                Some(plate.material.name().into()),
                format!(
                    "is outside the scope of {} ({}), which covers {}",
                    scope.standard,
                    f.preset.name(),
                    scope
                        .materials
                        .iter()
                        .map(|m| m.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            );
        }
        let inside =
            t_mm >= scope.min_thickness_mm && scope.max_thickness_mm.is_none_or(|m| t_mm <= m);
        if t_mm.is_finite() && !inside {
            let range = match scope.max_thickness_mm {
                Some(m) => format!("{} to {} mm", fmt(scope.min_thickness_mm), fmt(m)),
                None => format!("{} mm and over", fmt(scope.min_thickness_mm)),
            };
            c.fail(
                "plate.thickness_mm",
                Some(fmt(t_mm)),
                format!(
                    "is outside the scope of {} ({range}; {})",
                    scope.standard, scope.source
                ),
            );
        }
    }
    let edge_band = match f.edge_band_mm {
        Some(b) => mm(c.within(
            "pattern.edge_band_mm",
            b,
            (0.0, false),
            (plate.width * 500.0, true),
            "mm (up to half the plate width)",
        )),
        None => band_default,
    };
    let gauges = f.gauges.as_ref().and_then(|g| gauge_grid(g, c));
    let min_coverage = f.min_coverage_percent.map(|p| {
        c.within(
            "pattern.min_coverage_percent",
            p,
            (0.0, false),
            (100.0, true),
            "percent",
        ) / 100.0
    });
    PatternSpec {
        pattern,
        gauges,
        edge_band,
        min_coverage,
    }
}

/// The mission's name names its run folder: one plain file name, never a path.
fn plain_file_name(name: &str) -> Result<(), &'static str> {
    if name.is_empty() || name == "." || name == ".." {
        return Err("must name the mission");
    }
    if name.len() > 100 {
        return Err("must be at most 100 characters (it names the run folder)");
    }
    if name
        .chars()
        .any(|ch| ch == '/' || ch == '\\' || ch == ':' || ch.is_control())
    {
        return Err(
            "must be a plain file name (it names the run folder): no /, \\, : or control characters",
        );
    }
    Ok(())
}

fn ratios(c: &mut Checker<'_>, field: &str, v: Vec<f64>) -> Vec<f64> {
    if v.len() > super::bounds::MAX_LIST {
        c.fail(
            field,
            Some(format!("{} entries", v.len())),
            format!("must have at most {} entries", super::bounds::MAX_LIST),
        );
        return Vec::new();
    }
    for (i, r) in v.iter().enumerate() {
        c.within(
            &format!("{field}[{i}]"),
            *r,
            (0.0, false),
            (1.0, false),
            "(a ratio strictly between 0 and 1)",
        );
        if v[..i].iter().any(|q| (q - r).abs() < 1e-9) {
            c.fail(
                &format!("{field}[{i}]"),
                Some(fmt(*r)),
                "repeats an earlier ratio",
            );
        }
    }
    v
}

fn gauge_grid(g: &file::GaugeGridFile, c: &mut Checker<'_>) -> Option<GaugeGrid> {
    let margin = mm(c.non_negative(
        "pattern.gauges.margin_mm",
        g.margin_mm.unwrap_or(100.0),
        "mm",
    ));
    match (g.spacing_mm, g.counts) {
        (Some(s), None) => {
            let [sx, sy] = s.pair();
            let sx = c.positive("pattern.gauges.spacing_mm", sx, "mm");
            let sy = c.positive("pattern.gauges.spacing_mm", sy, "mm");
            Some(GaugeGrid::Spacing {
                spacing: [mm(sx), mm(sy)],
                margin,
            })
        }
        (None, Some(counts)) => {
            if counts.contains(&0) {
                c.fail(
                    "pattern.gauges.counts",
                    Some(format!("{counts:?}")),
                    "must be at least 1 in each direction",
                );
            }
            let total = counts.iter().map(|&n| n as u64).product::<u64>();
            if total > super::bounds::MAX_GAUGES {
                c.fail(
                    "pattern.gauges.counts",
                    Some(format!("{counts:?}")),
                    format!(
                        "places {total} gauges: at most {} in a grid",
                        super::bounds::MAX_GAUGES
                    ),
                );
            }
            Some(GaugeGrid::Counts { counts, margin })
        }
        _ => {
            c.fail(
                "pattern.gauges",
                None,
                "give exactly one of spacing_mm or counts",
            );
            None
        }
    }
}

/// Most consecutive refused frames a mission may allow before the localization-lost stop
/// (10 s at 10 Hz).
const MAX_REFUSED_RUN: u32 = 100;
/// Largest share of its heading error the heading loop may correct in one tick: the loop
/// overshoots above 1 and diverges at 2.
const MAX_HEADING_GAIN: f64 = 1.5;
/// The motor mismatch a line must be held against (the simulator's when larger), and the
/// steady skew allowed under it.
const HELD_MISMATCH: f64 = 0.05;
const MAX_STEADY_SKEW_DEG: f64 = 1.0;

/// Whether the target system's gains can hold a line on this crawler. Each tick the wheels
/// differ by 2·K_p·θ, turning the crawler by 2·K_p·θ·Δt/track: that fraction g of the heading
/// error is corrected per tick (discrete loop stable for g < 2). Against a motor mismatch m at
/// set speed v the loop settles at a skew θ = m·v/(2·K_p), which must stay small.
fn gains(m: &Mission, c: &mut Checker<'_>) {
    let (ctl, track) = (&m.control, m.crawler.track_width);
    let dt = 1.0 / ctl.rate_hz;
    let per_deg = |kp_rad: f64| kp_rad * std::f64::consts::PI / 180.0 * 1e3;
    let g = 2.0 * ctl.kp * dt / track;
    if g > MAX_HEADING_GAIN {
        c.fail(
            "control.kp_mm_s_per_deg",
            Some(fmt(per_deg(ctl.kp))),
            format!(
                "too high for a {:.0} mm track at {} Hz: each tick would correct {g:.2} of the heading error (the loop overshoots above 1 and diverges at 2); at most {:.1}",
                track * 1e3,
                fmt(ctl.rate_hz),
                per_deg(MAX_HEADING_GAIN * track / (2.0 * dt))
            ),
        );
    }
    let mismatch = HELD_MISMATCH.max(m.simulation.motor_mismatch);
    let skew = (mismatch * ctl.set_speed / (2.0 * ctl.kp)).to_degrees();
    if skew.is_nan() || skew > MAX_STEADY_SKEW_DEG {
        c.fail(
            "control.kp_mm_s_per_deg",
            Some(fmt(per_deg(ctl.kp))),
            format!(
                "cannot hold a line: a {:.0} % motor mismatch at {} mm/s would leave {} of steady skew (limit {MAX_STEADY_SKEW_DEG}°); at least {:.2}",
                mismatch * 100.0,
                fmt(ctl.set_speed * 1e3),
                if skew.is_finite() { format!("{skew:.1}°") } else { "an unbounded drift".into() },
                per_deg(mismatch * ctl.set_speed / (2.0 * MAX_STEADY_SKEW_DEG.to_radians()))
            ),
        );
    }
}

/// A gauge grid places at most [`super::bounds::MAX_GAUGES`] gauges.
fn gauge_count(m: &Mission, c: &mut Checker<'_>) {
    if let Some(GaugeGrid::Spacing { spacing, margin }) = &m.pattern.gauges {
        let n = |extent: f64, s: f64| ((extent - 2.0 * margin).max(0.0) / s).floor() + 1.0;
        let total = n(m.plate.length, spacing[0]) * n(m.plate.width, spacing[1]);
        if total > super::bounds::MAX_GAUGES as f64 {
            c.fail(
                "pattern.gauges.spacing_mm",
                Some(format!(
                    "[{}, {}]",
                    fmt(spacing[0] * 1e3),
                    fmt(spacing[1] * 1e3)
                )),
                format!(
                    "places {total:.0} gauges on this plate: at most {} in a grid",
                    super::bounds::MAX_GAUGES
                ),
            );
        }
    }
}

/// Checks that need several sections at once: the plate against the crawler, the start pose.
fn cross_checks(m: &Mission, c: &mut Checker<'_>) {
    gains(m, c);
    gauge_count(m, c);
    let cr = &m.crawler;
    let clear = m.safety.min_edge_clearance;
    let room = 2.0 * (cr.pivot_radius() + clear);
    for (field, size) in [
        ("plate.width_mm", m.plate.width),
        ("plate.length_mm", m.plate.length),
    ] {
        if size < room {
            c.fail(
                field,
                Some(fmt(size * 1000.0)),
                format!(
                    "the plate is smaller than the crawler plus clearances: it needs at least {} mm to turn ({} mm footprint diagonal + 2 × {} mm clearance)",
                    fmt((room * 1000.0).ceil()),
                    fmt((2.0 * cr.pivot_radius() * 1000.0).round()),
                    fmt(clear * 1000.0)
                ),
            );
        }
    }
    if let Some(g) = &m.pattern.gauges {
        let margin = match g {
            GaugeGrid::Spacing { margin, .. } | GaugeGrid::Counts { margin, .. } => *margin,
        };
        if 2.0 * margin >= m.plate.width {
            c.fail(
                "pattern.gauges.margin_mm",
                Some(fmt(margin * 1000.0)),
                "leaves no room for gauges across the plate's width",
            );
        }
    }
    let s = &m.start;
    let along_extent = m.plate.extent_along(s.travel);
    let across = m.plate.extent_across(s.travel);
    let half_w = cr.footprint_width / 2.0;
    let half_l = cr.footprint_length / 2.0;
    if s.offset - half_w < clear || s.offset + half_w > across - clear {
        c.fail(
            "start.offset_mm",
            Some(fmt(s.offset * 1000.0)),
            format!(
                "puts the crawler's footprint closer than the {} mm clearance to an edge (allowed {} to {} mm)",
                fmt(clear * 1000.0),
                fmt((half_w + clear) * 1000.0),
                fmt((across - half_w - clear) * 1000.0)
            ),
        );
    }
    if s.distance_to_edge_ahead - half_l < clear
        || s.distance_to_edge_ahead + half_l > along_extent - clear
    {
        c.fail(
            "start.distance_to_edge_ahead_mm",
            Some(fmt(s.distance_to_edge_ahead * 1000.0)),
            format!(
                "puts the crawler's footprint closer than the {} mm clearance to an edge (allowed {} to {} mm)",
                fmt(clear * 1000.0),
                fmt((half_l + clear) * 1000.0),
                fmt((along_extent - half_l - clear) * 1000.0)
            ),
        );
    }
}

/// Places the start pose in the plate frame once the plate is known.
pub fn place_start(m: &mut Mission) {
    let s = &mut m.start;
    let along = m.plate.extent_along(s.travel) - s.distance_to_edge_ahead;
    let (x, y) = match s.travel {
        Travel::East => (along, s.offset),
        _ => (s.offset, along),
    };
    s.pose = Pose2::new(x, y, s.pose.heading);
}

#[cfg(test)]
mod start_tests {
    use super::unix_ns_of;

    #[test]
    fn utc_times_become_unix_nanoseconds_and_nonsense_does_not() {
        assert_eq!(unix_ns_of("1970-01-01T00:00:00Z"), Some(0));
        // `date -u -d 2026-01-01T00:00:00Z +%s` = 1767225600.
        assert_eq!(
            unix_ns_of("2026-01-01T00:00:00Z"),
            Some(1_767_225_600_000_000_000)
        );
        assert_eq!(
            unix_ns_of("2024-02-29T12:30:15Z"),
            Some(1_709_209_815_000_000_000)
        );
        for bad in [
            "2023-02-29T00:00:00Z",
            "2026-13-01T00:00:00Z",
            "2026-01-01 00:00:00",
            "1969-12-31T23:59:59Z",
            "soon",
        ] {
            assert_eq!(unix_ns_of(bad), None, "{bad}");
        }
    }
}
