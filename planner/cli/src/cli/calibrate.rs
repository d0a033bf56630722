//! `planner calibrate`: measure the camera's edge bleed (how far it sees a plate reach beyond
//! its edges) from depth frames of placements whose distances were measured with a tape, and
//! write the camera file with it. Refuses, saying why, when the evidence is weak.

use anyhow::{Context, Result, bail};
use planner_depth_edge::{Config, DepthEdge, EdgeTruth, bleed};
use planner_exec::depth_png;
use planner_mission::camera_file;
use planner_sdk::{DepthFrame, EdgeSide, LocalizationContext};
use std::collections::HashMap;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Camera file: intrinsics and mount (CONVENTIONS); its other side's bleed is kept.
    #[arg(long, value_name = "FILE")]
    camera: PathBuf,
    /// Plate thickness, mm.
    #[arg(long, value_name = "MM")]
    thickness_mm: f64,
    /// Which side of the crawler the measured edge is on.
    #[arg(long, value_enum)]
    edge: super::Side,
    /// The placements as measured: one JSON object per line with `frame`,
    /// `parallel_distance_mm`, `skew_deg` and optionally `perpendicular_distance_mm` (the shape
    /// `planner render` writes).
    #[arg(long, value_name = "FILE")]
    truth: PathBuf,
    /// The camera file to write (the input's, with this side's bleed).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Depth frames (16-bit PNG) or folders of them.
    #[arg(required = true, value_name = "FRAME")]
    frames: Vec<PathBuf>,
}

#[derive(Debug, serde::Deserialize)]
struct TruthLine {
    frame: String,
    parallel_distance_mm: f64,
    skew_deg: f64,
    #[serde(default)]
    perpendicular_distance_mm: Option<f64>,
}

fn read_truth(path: &std::path::Path) -> Result<HashMap<String, EdgeTruth>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = HashMap::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let t: TruthLine = serde_json::from_str(line)
            .with_context(|| format!("{}:{}: not a truth line", path.display(), i + 1))?;
        let finite = t.parallel_distance_mm.is_finite()
            && t.parallel_distance_mm > 0.0
            && t.skew_deg.is_finite()
            && t.skew_deg.abs() < 45.0
            && t.perpendicular_distance_mm
                .is_none_or(|d| d.is_finite() && d > 0.0);
        if !finite {
            bail!(
                "{}:{}: frame {}: distances must be positive millimetres and the skew within ±45°",
                path.display(),
                i + 1,
                t.frame
            );
        }
        out.insert(
            t.frame,
            EdgeTruth {
                parallel_distance: t.parallel_distance_mm / 1000.0,
                skew: t.skew_deg.to_radians(),
                perpendicular_distance: t.perpendicular_distance_mm.map(|d| d / 1000.0),
            },
        );
    }
    Ok(out)
}

pub fn run(a: Args) -> Result<ExitCode> {
    let camera = camera_file::load(&a.camera)?;
    if !(a.thickness_mm.is_finite() && a.thickness_mm > 0.0) {
        bail!(
            "--thickness-mm {}: must be a positive number of millimetres",
            a.thickness_mm
        );
    }
    let truth = read_truth(&a.truth)?;
    let side = EdgeSide::from(a.edge);
    let k = camera.intrinsics;
    let mut loc = DepthEdge::new(Config::default());
    let mut residuals = Vec::new();
    let (mut unmatched, mut no_edge) = (0usize, 0usize);
    for path in super::localize::frame_list(&a.frames)? {
        let name = super::localize::name_of(&path);
        let Some(t) = truth.get(&name) else {
            unmatched += 1;
            continue;
        };
        let img = depth_png::read_sized(&path, Some((k.width, k.height)))
            .with_context(|| format!("{}", path.display()))?;
        let frame = DepthFrame {
            data: &img.data,
            intrinsics: &k,
            time_s: 0.0,
        };
        let ctx = LocalizationContext {
            mount: &camera.mount,
            plate_thickness: a.thickness_mm / 1000.0,
            edge_side: side,
            raster_start: None,
            previous: None,
        };
        match loc.bleed_residuals(&frame, &ctx, t) {
            Some(r) => residuals.push(r),
            None => no_edge += 1,
        }
    }
    if unmatched > 0 {
        eprintln!(
            "{unmatched} frame(s) have no line in {} and were left out",
            a.truth.display()
        );
    }
    if no_edge > 0 {
        eprintln!("{no_edge} frame(s) showed no edge and were left out");
    }
    let measured =
        bleed::estimate(&residuals).map_err(|e| anyhow::anyhow!("calibration refused: {e}"))?;
    let mut all = camera.edge_bleed.unwrap_or_default();
    let side_name = match side {
        EdgeSide::Right => {
            all.right = measured;
            "right"
        }
        EdgeSide::Left => {
            all.left = measured;
            "left"
        }
    };
    let ahead = residuals
        .iter()
        .filter(|r| r.along_column.is_some())
        .count();
    super::out(&format!(
        "{side_name} edge, {} frames ({ahead} with the edge ahead): the plate seems to reach \
         {:.2} px beyond its edge along rows and {:.2} px along columns (± {:.2} px), and \
         {:.1} mm further out at every range (the mount's lateral error){}",
        measured.frames,
        measured.along_rows_px,
        measured.along_columns_px,
        measured.uncertainty_px,
        measured.outward_mm,
        if ahead < bleed::MIN_FRAMES {
            "; without the edge ahead a square window is assumed"
        } else {
            ""
        }
    ))?;
    std::fs::write(
        &a.out,
        camera_file::to_yaml(&camera.intrinsics, &camera.mount, Some(&all)),
    )
    .with_context(|| format!("cannot write {}", a.out.display()))?;
    super::out(&format!("wrote {}", a.out.display()))?;
    Ok(ExitCode::SUCCESS)
}
