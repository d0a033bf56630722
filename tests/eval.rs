//! The paper's tests reproduced: the dynamic test's target with fusion on, the paper's own
//! algorithm's errors driving, and the static table printed by the command line with the paper's
//! figures beside ours.

use planner_depth_edge::Mode;
use planner_exec::eval;
use planner_mission::file::FusionMode;
use std::process::Command;

fn work(name: &str) -> std::path::PathBuf {
    crate::common::scratch("eval", name)
}

#[test]
fn dynamic_test_holds_200_mm_within_3_mm_with_fusion() {
    for seed in [1, 2] {
        let ours = eval::dynamic_test(Mode::Robust, FusionMode::Kalman, seed, &work("kalman"));
        assert!(ours.completed);
        // Target: mean absolute cross-track error ≤ 3 mm; asserted with a margin.
        assert!(ours.mean_abs_mm <= 0.7 * 3.0, "seed {seed}: {ours:?}");
        let raw = eval::dynamic_test(Mode::Robust, FusionMode::Off, seed, &work("off"));
        assert!(raw.completed);
        // Fusion smooths the estimate the controller steers on.
        assert!(
            ours.edge_rmse_mm < raw.edge_rmse_mm,
            "seed {seed}: fused {ours:?} vs raw {raw:?}"
        );
    }
}

/// The paper's own algorithm driving Section IV.B's metre on the calibrated steel profile: it
/// completes, its skew error is the paper's (0.49°, to which the camera's shake while driving is
/// fitted) and its edge error, which nothing was fitted to, the paper's 4.6 mm, each within ±30 %.
#[test]
fn the_papers_algorithm_drives_the_dynamic_test_with_the_papers_errors() {
    let rows: Vec<_> = (1..=3)
        .map(|seed| eval::dynamic_test(Mode::Paper, FusionMode::Off, seed, &work("paper")))
        .collect();
    assert!(rows.iter().all(|r| r.completed), "{rows:?}");
    let mean = |f: &dyn Fn(&eval::DynamicRow) -> f64| rows.iter().map(f).sum::<f64>() / 3.0;
    let (skew, edge) = (mean(&|r| r.skew_rmse_deg), mean(&|r| r.edge_rmse_mm));
    assert!(
        (skew / 0.49 - 1.0).abs() <= 0.3,
        "skew RMSE {skew:.2}° {rows:?}"
    );
    assert!(
        (edge / 4.6 - 1.0).abs() <= 0.3,
        "edge RMSE {edge:.1} mm {rows:?}"
    );
}

/// Table 4 on the calibrated profiles, by the paper's own algorithm: at 240 lux its edge RMSE
/// within ±30 % of the paper's 3.7 mm and its skew within a factor of 2 of 0.10°; across the
/// lighting, the paper's order of edge errors (2 lux worst, then paper at 210 lux, then steel at
/// 240, 1708 and 886 lux).
#[test]
fn the_papers_algorithm_gives_table_4_on_the_calibrated_profiles() {
    let edge = |name: &str, seed: u64| {
        let p = planner_scene::profile::by_name(name).unwrap();
        eval::static_protocol(&p, Mode::Paper, seed)
    };
    let at240 = edge("steel-240lux", 1);
    assert!((at240.edge_mm / 3.7 - 1.0).abs() <= 0.3, "{at240:?}");
    assert!((0.05..=0.2).contains(&at240.skew_deg), "{at240:?}");
    let order = [
        "steel-2lux",
        "paper-210lux",
        "steel-240lux",
        "steel-1708lux",
        "steel-886lux",
    ];
    // Over three seeds of 20 placements: one seed's 20 order the closest pairs (1708 and 886
    // lux, 2.8 and 2.5 mm in Table 4) by chance.
    let errors: Vec<f64> = order
        .iter()
        .map(|n| (1..=3).map(|seed| edge(n, seed).edge_mm).sum::<f64>() / 3.0)
        .collect();
    assert!(
        errors.windows(2).all(|w| w[0] > w[1]),
        "{order:?}: {errors:?}"
    );
}

#[test]
fn static_table_prints_both_modes_beside_the_paper() {
    let out = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["eval", "static", "--profile", "steel-240lux"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("steel-240lux"))
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert!(
        rows[0].contains("robust") && rows[0].contains("0.4 / 4.2 / 3.7 mm / 0.1°"),
        "{}",
        rows[0]
    );
    assert!(rows[1].contains("paper"));
    let edge = |row: &str| -> f64 {
        let cols: Vec<&str> = row.split_whitespace().collect();
        cols[6].parse().unwrap()
    };
    assert!(
        edge(rows[0]) < 2.0 && edge(rows[0]) < edge(rows[1]),
        "{text}"
    );
}
