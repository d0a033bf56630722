//! `planner render`: synthetic depth frames of the paper's static protocol, with the camera file
//! and the exact truth, so that `planner localize` can be tried without a camera.

use anyhow::{Context, Result, bail};
use planner_exec::depth_png;
use planner_mission::camera_file;
use planner_scene::{Renderer, Scene, placements, profile, reference_mount};
use planner_sdk::{EdgeSide, Intrinsics};
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder to write `frame-NNN.png`, `camera.yaml` and `truth.jsonl` into.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Noise profile: steel-2lux, steel-240lux, steel-886lux, steel-1708lux, paper-210lux,
    /// aluminium-218lux (calibrated stereo models), their `-per-pixel` stress cases, or exact.
    #[arg(long, default_value = "steel-240lux")]
    profile: String,
    /// The profile's edge fattening replaced by this many pixels.
    #[arg(long, value_name = "PX")]
    fattening_px: Option<f64>,
    /// Radius of the plate's rounded top edges, mm.
    #[arg(long, default_value_t = 0.0, value_name = "MM")]
    edge_radius_mm: f64,
    /// Bow of the plate along its length, mm.
    #[arg(long, default_value_t = 0.0, value_name = "MM")]
    bow_mm: f64,
    /// Number of placements.
    #[arg(long, default_value_t = 20)]
    count: usize,
    /// Seed of the placements and the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Side of the crawler the followed edge is on.
    #[arg(long, value_enum, default_value = "right")]
    edge: super::Side,
    /// Plate length, mm.
    #[arg(long, default_value_t = 2000.0)]
    length_mm: f64,
    /// Plate width, mm.
    #[arg(long, default_value_t = 1000.0)]
    width_mm: f64,
    /// Plate thickness, mm.
    #[arg(long, default_value_t = 12.0)]
    thickness_mm: f64,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let noise = if a.profile == "exact" {
        planner_scene::Profile::EXACT
    } else {
        profile::by_name(&a.profile).with_context(|| {
            format!(
                "unknown profile {:?}; known: exact, {}",
                a.profile,
                profile::names().join(", ")
            )
        })?
    };
    let noise = match a.fattening_px {
        Some(px) if !(px.is_finite() && (0.0..=8.0).contains(&px)) => {
            bail!("--fattening-px {px}: must lie in [0, 8] pixels")
        }
        Some(px) => noise.with_fattening(px),
        None => noise,
    };
    if !(a.edge_radius_mm.is_finite() && (0.0..=a.thickness_mm).contains(&a.edge_radius_mm)) {
        bail!(
            "--edge-radius-mm {}: must lie between 0 and the plate's thickness",
            a.edge_radius_mm
        );
    }
    if !(a.bow_mm.is_finite() && a.bow_mm.abs() <= 100.0) {
        bail!("--bow-mm {}: must lie within ±100 mm", a.bow_mm);
    }
    for (name, v) in [
        ("length", a.length_mm),
        ("width", a.width_mm),
        ("thickness", a.thickness_mm),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("--{name}-mm {v}: must be a positive number of millimetres");
        }
    }
    if a.length_mm < 1600.0 || a.width_mm < 500.0 {
        bail!(
            "the static protocol places the crawler 1400 mm from the edge ahead and 200 mm from the side: the plate must be at least 1600 × 500 mm"
        );
    }
    let scene = Scene {
        edge_radius: a.edge_radius_mm / 1000.0,
        bow: a.bow_mm / 1000.0,
        ..Scene::flat(
            a.length_mm / 1000.0,
            a.width_mm / 1000.0,
            a.thickness_mm / 1000.0,
        )
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let k = Intrinsics::D435_848X480;
    let mount = reference_mount();
    let side = EdgeSide::from(a.edge);
    std::fs::write(
        a.out.join("camera.yaml"),
        camera_file::to_yaml(&k, &mount, None),
    )?;
    let truth_path = a.out.join("truth.jsonl");
    let mut truth = std::fs::File::create(&truth_path)
        .with_context(|| format!("cannot write {}", truth_path.display()))?;
    let mut r = Renderer::new(a.seed ^ 0x5EED);
    let mut data = Vec::new();
    for (i, p) in placements(&scene, &mount, k, side, a.seed, a.count)
        .iter()
        .enumerate()
    {
        let name = format!("frame-{i:03}.png");
        r.render(&scene, &p.shot, &noise, &mut data);
        depth_png::write(&a.out.join(&name), k.width, k.height, &data)?;
        let line = json!({
            "frame": name,
            "parallel_distance_mm": p.truth.parallel_distance * 1e3,
            "skew_deg": p.truth.skew.to_degrees(),
            "perpendicular_distance_mm": p.truth.perpendicular_distance * 1e3,
            "edge_side": p.truth.side.name(),
            "x_mm": p.shot.pose.x * 1e3,
            "y_mm": p.shot.pose.y * 1e3,
            "heading_deg": p.shot.pose.heading.to_degrees(),
            "pitch_error_deg": p.pitch_error.to_degrees(),
            "roll_error_deg": p.roll_error.to_degrees(),
            "profile": noise.name,
        });
        writeln!(truth, "{line}")?;
    }
    super::out(&format!(
        "wrote {} frames ({}), camera.yaml and truth.jsonl to {}",
        a.count,
        noise.name,
        a.out.display()
    ))?;
    super::out(&format!(
        "try: planner localize --camera {0}/camera.yaml --thickness-mm {1} --edge {2} {0}",
        a.out.display(),
        a.thickness_mm,
        side.name()
    ))?;
    Ok(ExitCode::SUCCESS)
}
