//! The camera file (CONVENTIONS): intrinsics in the RealSense SDK's shape plus the mount
//! (metres and degrees, the SDK's extrinsics shape). Parsed through the mission's YAML module,
//! so errors name the file, line, field and value the same way.

use crate::check::Checker;
use crate::error::{Diagnostic, Diagnostics, MissionError};
use crate::file::IntrinsicsFile;
use crate::{resolve, yaml};
use planner_depth_edge::EdgeBleed;
use planner_sdk::math::Point3;
use planner_sdk::{CameraMount, Intrinsics};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The mount as written in a camera file (metres, degrees).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MountMetres {
    /// Forward of the crawler origin, m.
    pub x: f64,
    /// Left of it, m.
    pub y: f64,
    /// Above the plate, m.
    pub z: f64,
    /// Pitch, degrees, positive looks down.
    pub pitch_deg: f64,
    /// Roll, degrees.
    #[serde(default)]
    pub roll_deg: f64,
    /// Yaw, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraYaml {
    intrinsics: IntrinsicsFile,
    mount: MountMetres,
    #[serde(default)]
    edge_bleed: Option<EdgeBleed>,
}

/// A checked camera file.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFile {
    /// The stream's intrinsics.
    pub intrinsics: Intrinsics,
    /// The nominal mount.
    pub mount: CameraMount,
    /// How far this camera sees a plate reach beyond its edges, as `planner calibrate`
    /// measured it (none: not calibrated).
    pub edge_bleed: Option<EdgeBleed>,
}

/// Reads and checks a camera file.
pub fn load(path: &Path) -> Result<CameraFile, MissionError> {
    let text = std::fs::read_to_string(path).map_err(|source| MissionError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let diagnostics = |items| Diagnostics {
        file: path.to_path_buf(),
        items,
    };
    let raw: CameraYaml = yaml::parse(&text).map_err(|f| {
        let mut d = Diagnostic::new("", f.message);
        d.location = f.location;
        MissionError::Parse(diagnostics(vec![d]))
    })?;
    let locations = yaml::FieldLocations::index(&text);
    let mut c = Checker::new(&locations);
    let intrinsics = resolve::intrinsics(&raw.intrinsics, "intrinsics", &mut c);
    let m = &raw.mount;
    c.finite("mount.x", m.x);
    c.finite("mount.y", m.y);
    c.positive("mount.z", m.z, "metres above the plate");
    c.within(
        "mount.pitch_deg",
        m.pitch_deg,
        (0.0, false),
        (90.0, false),
        "degrees (the camera must look down)",
    );
    c.within(
        "mount.roll_deg",
        m.roll_deg,
        (-45.0, true),
        (45.0, true),
        "degrees",
    );
    c.within(
        "mount.yaw_deg",
        m.yaw_deg,
        (-90.0, true),
        (90.0, true),
        "degrees",
    );
    if let Some(b) = &raw.edge_bleed
        && let Err(message) = b.check()
    {
        c.fail("edge_bleed", None, message);
    }
    if !c.is_clean() {
        return Err(MissionError::Invalid(diagnostics(c.finish())));
    }
    Ok(CameraFile {
        edge_bleed: raw.edge_bleed,
        intrinsics,
        mount: CameraMount {
            position: Point3::new(m.x, m.y, m.z),
            yaw: m.yaw_deg.to_radians(),
            pitch: m.pitch_deg.to_radians(),
            roll: m.roll_deg.to_radians(),
        },
    })
}

/// The camera file's text for `intrinsics` and `mount`, and the bleed when it was measured.
pub fn to_yaml(intrinsics: &Intrinsics, mount: &CameraMount, bleed: Option<&EdgeBleed>) -> String {
    let mut text = format!(
        "intrinsics: {{width: {}, height: {}, fx: {}, fy: {}, ppx: {}, ppy: {}, depth_scale: {}}}\n\
         mount: {{x: {}, y: {}, z: {}, pitch_deg: {}, roll_deg: {}, yaw_deg: {}}}   # metres, degrees\n",
        intrinsics.width,
        intrinsics.height,
        intrinsics.fx,
        intrinsics.fy,
        intrinsics.ppx,
        intrinsics.ppy,
        intrinsics.depth_scale,
        mount.position.x,
        mount.position.y,
        mount.position.z,
        (mount.pitch.to_degrees() * 1e6).round() / 1e6,
        (mount.roll.to_degrees() * 1e6).round() / 1e6,
        (mount.yaw.to_degrees() * 1e6).round() / 1e6,
    );
    if let Some(b) = bleed {
        let side = |s: &planner_depth_edge::Bleed| {
            format!(
                "{{along_rows_px: {:.3}, along_columns_px: {:.3}, uncertainty_px: {:.3}, \
                 outward_mm: {:.2}, frames: {}}}",
                s.along_rows_px, s.along_columns_px, s.uncertainty_px, s.outward_mm, s.frames
            )
        };
        text.push_str(&format!(
            "# How far this camera sees a plate reach beyond its edges (planner calibrate), px.\n\
             edge_bleed:\n  right: {}\n  left: {}\n",
            side(&b.right),
            side(&b.left)
        ));
    }
    text
}
