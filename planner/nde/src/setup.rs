//! `/Properties` and `/Public/Setup`: the file's description and the inspection's set-up as the
//! format's JSON Schemas (4.3.0) give them. Scenario "General Mapping": U along the plate's
//! length (X, the receipt lines' direction), V across it (Y); the crawler's wheel odometry is
//! the motion device; one group for the line scans (two gates: the flaw gate between the front
//! wall's and the back wall's dead zones, and the back-wall gate about the plate's thickness,
//! whose peak time is the thickness) and one for the spot gauges (their thickness as a time).

use crate::grid::Grid;
use planner_plan::plan::Plan;
use serde_json::{Value, json};

/// The format's version the files follow.
pub const FORMAT_VERSION: &str = "4.3.0";

/// Dataset ids of the line-scan group, in order.
pub const ECHO_PEAK: usize = 0;
/// The flaw gate's peak time, s.
pub const ECHO_TIME: usize = 1;
/// The back wall's amplitude.
pub const BACK_WALL_PEAK: usize = 2;
/// The back wall's time, s: the thickness.
pub const BACK_WALL_TIME: usize = 3;
/// Which cells hold data.
pub const SCAN_STATUS: usize = 4;
/// Dataset ids of the gauge group.
pub const GAUGE_TIME: usize = 0;
/// Which cells hold a gauge.
pub const GAUGE_STATUS: usize = 1;

/// Group ids.
pub const SCAN_GROUP: usize = 0;
/// The spot gauges' group.
pub const GAUGE_GROUP: usize = 1;

/// A dataset's class name in its path.
pub fn class_of(group: usize, dataset: usize) -> &'static str {
    match (group, dataset) {
        (SCAN_GROUP, ECHO_PEAK | BACK_WALL_PEAK) => "CScanPeak",
        (SCAN_GROUP, SCAN_STATUS) | (GAUGE_GROUP, GAUGE_STATUS) => "CScanStatus",
        _ => "CScanTime",
    }
}

/// The name of dataset `dataset` of group `group` in its group's `Datasets`.
pub fn name_of(group: usize, dataset: usize) -> String {
    format!("{dataset}-{}", class_of(group, dataset))
}

/// Where dataset `dataset` of group `group` lives.
pub fn path_of(group: usize, dataset: usize) -> String {
    format!(
        "/Public/Groups/{group}/Datasets/{}",
        name_of(group, dataset)
    )
}

/// `/Properties`.
pub fn properties(created_utc: &str) -> Value {
    json!({
        "$schema": "./Properties-Schema-4.3.0.json",
        "file": {
            "createdByAppName": "planner",
            "createdByAppVersion": env!("CARGO_PKG_VERSION"),
            "creationDate": created_utc,
            "formatVersion": FORMAT_VERSION,
            "description": "Receipt inspection of a steel plate by an autonomous crawler: line scans and spot thickness gauges",
        },
        "methods": ["UT"],
    })
}

fn dims(g: &Grid) -> Value {
    json!([
        {"axis": "UCoordinate", "offset": 0.0, "quantity": g.nu, "resolution": g.resolution, "motionDeviceId": 0},
        {"axis": "VCoordinate", "offset": 0.0, "quantity": g.nv, "resolution": g.resolution, "motionDeviceId": 0},
    ])
}

fn dataset(group: usize, id: usize, name: &str, value: Value, g: &Grid) -> Value {
    json!({
        "id": id,
        "name": name,
        "dataClass": class_of(group, id),
        "storageMode": "Paintbrush",
        "dataValue": value,
        "path": path_of(group, id),
        "dimensions": dims(g),
    })
}

/// The A-scan's length, s: the sound path to a quarter past the back wall.
pub fn ascan_length(plan: &Plan) -> f64 {
    let m = &plan.mission;
    2.0 * 1.25 * m.plate.thickness / m.plate.material.longitudinal_velocity()
}

/// `/Public/Setup` for `plan` on grid `g`.
pub fn setup(plan: &Plan, g: &Grid) -> Value {
    let m = &plan.mission;
    let v = m.plate.material.longitudinal_velocity();
    let t = m.plate.thickness;
    let length = ascan_length(plan);
    let seconds =
        json!({"min": 0.0, "max": length, "unitMin": 0.0, "unitMax": length, "unit": "Seconds"});
    let percent =
        json!({"min": 0.0, "max": 1.0, "unitMin": 0.0, "unitMax": 100.0, "unit": "Percent"});
    let status = json!({"unit": "Bitfield", "hasData": 1});
    // The flaw gate: from 3 mm below the surface to 3 mm above the back wall; the back-wall
    // gate: 3 mm either side of the thickness (sound path, seconds).
    let dz = (0.003f64).min(t / 4.0);
    let sp = |d: f64| 2.0 * d / v;
    let gate = |id: usize, name: &str, from: f64, to: f64| {
        json!({
            "id": id,
            "name": name,
            "geometry": "SoundPath",
            "start": sp(from),
            "length": sp(to - from).max(1e-9),
            "threshold": m.probe.gate * 100.0,
            "thresholdPolarity": "Absolute",
            "synchronization": {"mode": "Pulse"},
        })
    };
    // The pulse-echo acquisition both groups' gates read.
    let acquisition = json!({
        "id": 0,
        "implementation": "Hardware",
        "inputs": [],
        "outputs": [],
        "dataMappingId": 0,
        "ultrasonicConventional": {
            "pulseEcho": {"probeId": 0},
            "waveMode": "Longitudinal",
            "velocity": v,
            "wedgeDelay": 0.0,
            "rectification": "Full",
            "digitizingFrequency": 100e6,
            "beams": [{"id": 0, "refractedAngle": 0.0, "ascanStart": 0.0, "ascanLength": length}],
        },
    });
    let output = |id: usize, dataset: usize, class: &str| json!({"id": id, "datasetId": dataset, "dataClass": class});
    let scans = json!({
        "id": SCAN_GROUP,
        "name": "Line scans",
        "datasets": [
            dataset(SCAN_GROUP, ECHO_PEAK, "Flaw gate amplitude", percent.clone(), g),
            dataset(SCAN_GROUP, ECHO_TIME, "Flaw gate time", seconds.clone(), g),
            dataset(SCAN_GROUP, BACK_WALL_PEAK, "Back wall amplitude", percent.clone(), g),
            dataset(SCAN_GROUP, BACK_WALL_TIME, "Back wall time (thickness)", seconds.clone(), g),
            dataset(SCAN_GROUP, SCAN_STATUS, "Line scan status", status.clone(), g),
        ],
        "processes": [
            acquisition.clone(),
            {
                "id": 1,
                "implementation": "Software",
                "inputs": [{"processId": 0}],
                "outputs": [
                    output(0, ECHO_PEAK, "CScanPeak"),
                    output(1, ECHO_TIME, "CScanTime"),
                    output(2, BACK_WALL_PEAK, "CScanPeak"),
                    output(3, SCAN_STATUS, "CScanStatus"),
                ],
                "dataMappingId": 0,
                "ultrasonicGates": [
                    gate(0, "Flaw", dz, (t - dz).max(dz + 1e-4)),
                    gate(1, "Back wall", (t - dz).max(0.0), t + dz),
                ],
            },
            {
                "id": 2,
                "implementation": "Software",
                "inputs": [{"processId": 1}],
                "outputs": [output(0, BACK_WALL_TIME, "CScanTime")],
                "dataMappingId": 0,
                "thickness": {"min": 0.0, "max": 2.0 * t, "gates": [{"id": 1, "gateDetection": "MaximumPeak"}]},
            },
        ],
    });
    let gauges = json!({
        "id": GAUGE_GROUP,
        "name": "Spot gauges",
        "datasets": [
            dataset(GAUGE_GROUP, GAUGE_TIME, "Gauge thickness (as time)", seconds.clone(), g),
            dataset(GAUGE_GROUP, GAUGE_STATUS, "Gauge status", status, g),
        ],
        "processes": [
            acquisition.clone(),
            {
                "id": 1,
                "implementation": "Software",
                "inputs": [{"processId": 0}],
                "outputs": [output(0, GAUGE_TIME, "CScanTime"), output(1, GAUGE_STATUS, "CScanStatus")],
                "dataMappingId": 0,
                "thickness": {"min": 0.0, "max": 2.0 * t, "gates": [{"id": 0, "gateDetection": "MaximumPeak"}]},
            },
        ],
    });
    let c = &m.crawler;
    let steps_per_m =
        f64::from(c.encoder_counts_per_rev) / (std::f64::consts::TAU * c.wheel_radius);
    json!({
        "$schema": "./Setup-Schema-4.3.0.json",
        "version": FORMAT_VERSION,
        "scenario": "General Mapping",
        "groups": [scans, gauges],
        "dataMappings": [{
            "id": 0,
            "specimenId": 0,
            "surfaceId": 0,
            "discreteGrid": {
                "scanPattern": "RasterScan",
                "uCoordinateOrientation": "Length",
                "dimensions": dims(g),
            },
        }],
        "probes": [{
            "id": 0,
            "model": m.probe.plugin.plugin.clone(),
            "serie": "CONTACT",
            "conventionalRound": {
                "centralFrequency": m.probe.beam.frequency,
                "diameter": m.probe.beam.element_along,
                "elements": [{"id": 0, "acquisitionUnitId": 0, "connectorName": "P1"}],
            },
            "wedgeAssociation": {"wedgeId": 0, "mountingLocationId": 0},
        }],
        "wedges": [{
            "id": 0,
            "model": "Contact",
            "serie": "Default",
            "angleBeamWedge": {
                "width": 0.05,
                "height": 0.02,
                "length": 0.05,
                "longitudinalVelocity": 2330.0,
                "mountingLocations": [{"id": 0, "wedgeAngle": 0.0, "primaryOffset": 0.0, "secondaryOffset": 0.0, "tertiaryOffset": 0.0}],
            },
            "positioning": {"specimenId": 0, "surfaceId": 0, "uCoordinateOffset": 0.0, "vCoordinateOffset": 0.0, "skewAngle": 90.0},
        }],
        "specimens": [{
            "id": 0,
            "plateGeometry": {
                "width": m.plate.width,
                "length": m.plate.length,
                "thickness": t,
                "surfaces": [{"id": 0, "name": "Top"}],
                "material": {
                    "name": m.plate.material.name(),
                    "longitudinalWave": {"nominalVelocity": v},
                    "transversalVerticalWave": {"nominalVelocity": m.plate.material.transverse_velocity()},
                    "density": m.plate.material.density(),
                },
            },
        }],
        "acquisitionUnits": [{
            "id": 0,
            "platform": "planner",
            "name": m.probe.plugin.plugin.clone(),
            "model": m.probe.plugin.plugin.clone(),
            // A sample each control tick.
            "acquisitionRate": m.control.rate_hz,
        }],
        "motionDevices": [{
            "id": 0,
            "name": "Crawler wheel odometry, fused with the depth camera's edge fixes",
            "encoder": {"mode": "Quadrature", "stepResolution": steps_per_m},
        }],
    })
}
