//! `planner localize`: run the depth-edge localizer on depth frames (PNG files or a folder of
//! them) and print one result per frame, as a table or as JSON lines (CONVENTIONS).

use anyhow::{Context, Result, bail};
use planner_depth_edge::{Config, DepthEdge, Mode};
use planner_exec::depth_png;
use planner_mission::camera_file;
use planner_sdk::{
    DepthFrame, EdgeEstimate, EdgeSide, EstimateQuality, Intrinsics, Localization,
    LocalizationContext, Localizer,
};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ModeArg {
    Robust,
    Paper,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Camera file: intrinsics and mount (CONVENTIONS).
    #[arg(long, value_name = "FILE")]
    camera: PathBuf,
    /// Plate thickness, mm.
    #[arg(long, value_name = "MM")]
    thickness_mm: f64,
    /// Which side of the crawler the followed edge is on (with --mcap: taken leg by leg from
    /// the recording, this only for legs that do not say).
    #[arg(long, value_enum, required_unless_present = "mcap")]
    edge: Option<super::Side>,
    /// Edge extraction: `robust` (default) or the paper's raster.
    #[arg(long, value_enum, default_value = "robust")]
    mode: ModeArg,
    /// Localizer settings (the mission's `localization.config` map) as a YAML or JSON file.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Localize each frame on its own, without the previous frame's estimate.
    #[arg(long)]
    independent: bool,
    /// One JSON object per line per frame instead of a table.
    #[arg(long)]
    json: bool,
    /// A RealSense recording (`.bag`) to localize on instead of PNG frames; its intrinsics and
    /// depth scale replace the camera file's (whose mount is still used). Needs a build with
    /// the `realsense` feature.
    #[arg(long, value_name = "FILE.bag", conflicts_with = "frames")]
    bag: Option<PathBuf>,
    /// A run's recording (`run.mcap`): localize on the depth frames it holds, with their
    /// recorded intrinsics (the camera file still gives the mount).
    #[arg(long, value_name = "FILE.mcap", conflicts_with_all = ["frames", "bag"])]
    mcap: Option<PathBuf>,
    /// Depth frames (16-bit PNG) or folders of them.
    #[arg(required_unless_present_any = ["bag", "mcap"], value_name = "FRAME")]
    frames: Vec<PathBuf>,
}

pub(super) fn frame_list(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("cannot list {}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x.eq_ignore_ascii_case("png")))
                .collect();
            found.sort();
            if found.is_empty() {
                bail!("{}: no .png frames in this folder", p.display());
            }
            out.extend(found);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

fn quality(q: &EstimateQuality) -> Value {
    json!({
        "edge_points": q.edge_points,
        "line_residual_mm": (q.line_residual * 1e5).round() / 100.0,
        "plane_residual_mm": (q.plane_residual * 1e5).round() / 100.0,
        "missing_fraction": (q.missing_fraction * 1e4).round() / 1e4,
    })
}

pub(super) fn name_of(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

fn estimate_json(frame: &str, e: &EdgeEstimate) -> Value {
    json!({
        "frame": frame,
        "parallel_distance_mm": (e.parallel_distance * 1e5).round() / 100.0,
        "skew_deg": (e.skew.to_degrees() * 1e4).round() / 1e4,
        "perpendicular_distance_mm": e.perpendicular_distance.map(|d| (d * 1e5).round() / 100.0),
        "edge_points": e.quality.edge_points,
        "quality": quality(&e.quality),
    })
}

fn refused_json(frame: &str, reason: &str, q: Option<&EstimateQuality>) -> Value {
    json!({
        "frame": frame,
        "parallel_distance_mm": null,
        "skew_deg": null,
        "perpendicular_distance_mm": null,
        "edge_points": q.map_or(0, |q| q.edge_points),
        "quality": q.map(quality),
        "refused": reason,
    })
}

pub fn run(a: Args) -> Result<ExitCode> {
    let camera = camera_file::load(&a.camera)?;
    if !(a.thickness_mm.is_finite() && a.thickness_mm > 0.0) {
        bail!(
            "--thickness-mm {}: must be a positive number of millimetres",
            a.thickness_mm
        );
    }
    let (mut cfg, own_bleed) = match &a.config {
        None => (Config::default(), false),
        Some(p) => {
            let value = super::read_settings(p)?;
            let cfg = Config::from_json(&value.to_string())
                .map_err(|e| anyhow::anyhow!("{}: depth-edge config: {e}", p.display()))?;
            (cfg, value.get("edge_bleed").is_some())
        }
    };
    // The camera's measured bleed, unless the settings give their own.
    if let (Some(b), false) = (camera.edge_bleed, own_bleed) {
        cfg.edge_bleed = b;
    }
    cfg.mode = match a.mode {
        ModeArg::Robust => Mode::Robust,
        ModeArg::Paper => Mode::Paper,
    };
    let mut loc = DepthEdge::new(cfg);
    let given = a.edge.map(EdgeSide::from);
    // Frames and bags say nothing of the edge: --edge is required for them.
    let side = || given.ok_or_else(|| "give --edge".to_string());
    // The recording is opened first, so that a bad one fails before any output.
    let mut bag_source = match &a.bag {
        None => None,
        Some(bag) => {
            let src = planner_realsense::open_recording(bag)
                .map_err(|e| anyhow::anyhow!("--bag {}: {e}", bag.display()))?;
            Some((bag, src))
        }
    };
    let mut previous: Option<EdgeEstimate> = None;
    // Frames localized, and refused (the unreadable among them).
    let mut tally = (0usize, 0usize);
    if !a.json {
        super::out(&format!(
            "{:<28} {:>12} {:>9} {:>12} {:>7} {:>9}  status",
            "frame", "parallel mm", "skew °", "ahead mm", "points", "resid mm"
        ))?;
    }
    // One frame through the localizer: its JSON line and its table row.
    let mut one = |name: &str,
                   side: Result<EdgeSide, String>,
                   fresh: bool,
                   frame: Result<(&[u16], &Intrinsics), String>|
     -> Result<()> {
        if fresh {
            previous = None;
        }
        let result =
            side.and_then(|side| frame.map(|f| (side, f)))
                .and_then(|(side, (data, k))| {
                    let frame = DepthFrame {
                        data,
                        intrinsics: k,
                        time_s: 0.0,
                    };
                    let ctx = LocalizationContext {
                        mount: &camera.mount,
                        plate_thickness: a.thickness_mm / 1000.0,
                        edge_side: side,
                        raster_start: None,
                        previous: if a.independent {
                            None
                        } else {
                            previous.as_ref()
                        },
                    };
                    loc.localize(&frame, &ctx)
                        .map_err(|e| format!("{name}: localizer fault: {e}"))
                });
        match &result {
            Ok(Localization::Estimate(_)) => tally.0 += 1,
            _ => tally.1 += 1,
        }
        let (json, row) = match &result {
            Ok(Localization::Estimate(e)) => {
                previous = Some(*e);
                (
                    estimate_json(name, e),
                    format!(
                        "{:<28} {:>12.1} {:>9.3} {:>12} {:>7} {:>9.2}  ok",
                        name,
                        e.parallel_distance * 1e3,
                        e.skew.to_degrees(),
                        e.perpendicular_distance
                            .map_or("-".into(), |d| format!("{:.1}", d * 1e3)),
                        e.quality.edge_points,
                        e.quality.line_residual * 1e3
                    ),
                )
            }
            Ok(Localization::Refused(r)) => (
                refused_json(name, &r.reason, r.quality.as_ref()),
                format!(
                    "{:<28} {:>12} {:>9} {:>12} {:>7} {:>9}  refused: {}",
                    name, "-", "-", "-", "-", "-", r.reason
                ),
            ),
            Err(reason) => (
                refused_json(name, reason, None),
                format!(
                    "{:<28} {:>12} {:>9} {:>12} {:>7} {:>9}  refused: {reason}",
                    name, "-", "-", "-", "-", "-"
                ),
            ),
        };
        super::out(&if a.json { json.to_string() } else { row })?;
        Ok(())
    };
    if let Some(path) = &a.mcap {
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        let rec = planner_telemetry::replay::read(&bytes)
            .map_err(|e| anyhow::anyhow!("--mcap {}: {e}", path.display()))?;
        if rec.frames.is_empty() {
            bail!(
                "--mcap {}: the recording holds no depth frame",
                path.display()
            );
        }
        let file = name_of(path);
        let mut leg_now = None;
        for (n, ((k, data), t)) in rec.frames.iter().zip(&rec.frame_times).enumerate() {
            // The leg under way when the frame was taken, and the edge it followed.
            let leg = rec.legs.iter().rev().find(|l| l.0 <= *t);
            // Another leg, another edge: what the last one tracked says nothing of it.
            let fresh = leg.map(|l| l.1) != leg_now;
            leg_now = leg.map(|l| l.1);
            let side = match (leg, given) {
                (Some((_, _, Some(side))), _) => Ok(*side),
                (_, Some(side)) => Ok(side),
                (Some((_, number, None)), None) => Err(format!(
                    "leg {number} follows no edge (driven on odometry); give --edge to localize it anyway"
                )),
                (None, None) => Err(
                    "the recording does not say which edge this frame's leg followed; give --edge"
                        .to_string(),
                ),
            };
            one(&format!("{file}#{}", n + 1), side, fresh, Ok((data, k)))?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    if let Some((bag, src)) = &mut bag_source {
        let file = name_of(bag);
        let mut n = 0u64;
        loop {
            let frame = src
                .next_frame()
                .map_err(|e| anyhow::anyhow!("--bag {}: {e}", bag.display()))?;
            let Some((k, data)) = frame else { break };
            n += 1;
            one(&format!("{file}#{n}"), side(), false, Ok((data, &k)))?;
        }
        if n == 0 {
            bail!(
                "--bag {}: the recording holds no depth frame",
                bag.display()
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    let k = camera.intrinsics;
    let mut unreadable = 0usize;
    let frames = frame_list(&a.frames)?;
    let (mut bytes, mut data) = (Vec::new(), Vec::new());
    for path in &frames {
        let name = name_of(path);
        match depth_png::read_into(path, Some((k.width, k.height)), &mut bytes, &mut data) {
            Err(e) => {
                unreadable += 1;
                one(&name, side(), false, Err(e.to_string()))?
            }
            Ok(_) => one(&name, side(), false, Ok((&data, &k)))?,
        }
    }
    eprintln!(
        "{} frame(s): {} localized, {} refused, {unreadable} unreadable",
        frames.len(),
        tally.0,
        tally.1 - unreadable
    );
    if unreadable > 0 {
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
