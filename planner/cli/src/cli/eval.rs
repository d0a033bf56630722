//! `planner eval static|dynamic`: the paper's tests on the simulator, beside its figures.

use anyhow::{Result, bail};
use planner_depth_edge::Mode;
use planner_exec::eval::{self, paper_table4};
use planner_mission::file::FusionMode;
use planner_scene::profile;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    test: Test,
}

#[derive(Debug, clap::Subcommand)]
enum Test {
    /// The static protocol: 20 placements near 200 mm / 1400 mm per noise profile (Table 4).
    Static {
        /// Only this profile (default: the calibrated stereo ones; a `-per-pixel` stress
        /// profile by name).
        #[arg(long)]
        profile: Option<String>,
        /// Seed of the placements and noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// The dynamic test: hold 200 mm from the edge over 1 m at 240 lux (Section IV.B).
    Dynamic {
        /// Runs averaged, with seeds 1..=N.
        #[arg(long, default_value_t = 3)]
        runs: u64,
    },
}

pub fn run(a: Args) -> Result<ExitCode> {
    match a.test {
        Test::Static {
            profile: only,
            seed,
        } => {
            let profiles: Vec<_> = match &only {
                Some(name) => match profile::by_name(name) {
                    Some(p) => vec![p],
                    None => bail!(
                        "unknown profile {name:?}; known: {}",
                        profile::names().join(", ")
                    ),
                },
                None => profile::calibrated().collect(),
            };
            super::out(
                "The paper rig on the simulator: its camera 1.5 mm off its nominal mount (fitted), \
                 the robust mode's camera calibrated first (planner calibrate); Table 4's real \
                 figures beside.",
            )?;
            super::out(&format!(
                "{:<18} {:<7} {:>9} {:>9} {:>10} {:>8} {:>9} {:>8}   paper (Z / Y / edge / skew)",
                "profile", "mode", "Z-noise", "Y-noise", "edge RMSE", "skew", "ahead", "refused"
            ))?;
            for p in profiles {
                for mode in [Mode::Robust, Mode::Paper] {
                    let r = eval::static_protocol(&p, mode, seed);
                    let paper = paper_table4(p.name)
                        .map(|(z, y, e, s)| format!("{z} / {y} / {e} mm / {s}°"))
                        .unwrap_or_default();
                    let figures = if r.refused == 20 {
                        format!("{:>9} {:>9} {:>10} {:>8} {:>9}", "-", "-", "-", "-", "-")
                    } else {
                        let ahead = if r.ahead_frames == 0 {
                            format!("{:>9}", "refused")
                        } else {
                            format!("{:>6.1} mm", r.ahead_mm)
                        };
                        format!(
                            "{:>6.1} mm {:>6.1} mm {:>7.1} mm {:>7.2}° {ahead}",
                            r.z_noise_mm, r.y_noise_mm, r.edge_mm, r.skew_deg
                        )
                    };
                    let mode_name = if mode == Mode::Robust {
                        "robust"
                    } else {
                        "paper"
                    };
                    super::out(&format!(
                        "{:<18} {:<7} {figures} {:>5}/20   {}",
                        p.name,
                        mode_name,
                        r.refused,
                        if mode == Mode::Robust {
                            paper
                        } else {
                            String::new()
                        }
                    ))?;
                }
            }
        }
        Test::Dynamic { runs } => {
            if runs == 0 {
                bail!("--runs must be at least 1");
            }
            let work = std::env::temp_dir().join(format!("planner-eval-{}", std::process::id()));
            super::out(&format!(
                "Section IV.B on the simulator: profile {} (the calibrated stereo model), 1 m at \
                 200 mm from the edge, {runs} run(s) averaged",
                eval::DYNAMIC_PROFILE
            ))?;
            super::out(&format!(
                "{:<30} {:>20} {:>12} {:>11} {:>10}",
                "configuration", "true error mean ± sd", "mean |error|", "edge RMSE", "skew RMSE"
            ))?;
            for (label, mode, fusion) in [
                ("paper raster, fusion off", Mode::Paper, FusionMode::Off),
                ("robust, fusion off", Mode::Robust, FusionMode::Off),
                (
                    "robust, Kalman fusion (ours)",
                    Mode::Robust,
                    FusionMode::Kalman,
                ),
            ] {
                let rows: Vec<_> = (1..=runs)
                    .map(|seed| eval::dynamic_test(mode, fusion, seed, &work))
                    .collect();
                let n = rows.len() as f64;
                let avg =
                    |f: &dyn Fn(&eval::DynamicRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
                let done = rows.iter().filter(|r| r.completed).count();
                super::out(&format!(
                    "{:<30} {:>10.1} ± {:>4.1} mm {:>9.1} mm {:>8.1} mm {:>9.2}°{}",
                    label,
                    avg(&|r| r.mean_mm),
                    avg(&|r| r.sd_mm),
                    avg(&|r| r.mean_abs_mm),
                    avg(&|r| r.edge_rmse_mm),
                    avg(&|r| r.skew_rmse_deg),
                    if done == rows.len() {
                        String::new()
                    } else {
                        format!(
                            "  ({} of {} runs stopped early)",
                            rows.len() - done,
                            rows.len()
                        )
                    }
                ))?;
            }
            super::out(&format!(
                "{:<30} {:>10} ± {:>4} mm {:>12} {:>8} mm {:>9}°",
                // The paper's crawler averaged 194.3 mm from the edge for a 200 mm target.
                "paper (Section IV.B, real)",
                -5.7,
                5.0,
                "",
                4.6,
                0.49
            ))?;
            let _ = std::fs::remove_dir_all(&work);
        }
    }
    Ok(ExitCode::SUCCESS)
}
