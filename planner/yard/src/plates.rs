//! A plate for the queue from its mission: what it is (id, heat, size, standard), what it
//! needs of a kit, and how long `planner plan` expects it to take. A mission whose plan cannot
//! be driven is refused here, before any crawler is sent to it.

use crate::db::PlateRow;
use crate::kit::Needs;
use crate::proto::NewPlate;
use planner_mission::Mission;
use planner_standards::{AstmLevel, Requirement};

/// The standard's word and its class or level, as the yard shows them.
pub fn standard_of(m: &Mission) -> (String, Option<String>) {
    match &m.acceptance.requirement {
        Requirement::En10160 { body, edge, .. } => {
            ("en10160".into(), Some(format!("{body}/{edge}")))
        }
        Requirement::Astm(AstmLevel::A435) => ("a435".into(), None),
        Requirement::Astm(l) => {
            let level = match l {
                AstmLevel::A578A => "A",
                AstmLevel::A578B => "B",
                _ => "C",
            };
            ("a578".into(), Some(level.into()))
        }
    }
}

/// The queue row of a new plate (state `queued`, planned for no one yet), or why not.
pub fn row_of(p: &NewPlate, entry: &str, utc: &str) -> Result<PlateRow, String> {
    let m = planner_mission::load_str(&p.mission_yaml, std::path::Path::new(&p.source))
        .map_err(|e| e.to_string())?;
    let plan = planner_plan::plan(&m);
    if !plan.feasible() {
        return Err(format!(
            "{}: the plan is not feasible ({}); see `planner plan`",
            p.source,
            plan.problem_summary()
        ));
    }
    let (standard, class) = standard_of(&m);
    Ok(PlateRow {
        entry: entry.into(),
        plate_id: m.plate.id.clone(),
        heat_number: m.plate.heat_number.clone(),
        grade: m.plate.grade.clone(),
        delivery: p.delivery.clone(),
        length_mm: m.plate.length * 1e3,
        width_mm: m.plate.width * 1e3,
        thickness_mm: m.plate.thickness * 1e3,
        standard,
        class,
        probe: m.probe.plugin.plugin.clone(),
        mission_name: m.name.clone(),
        expected_s: plan.totals.duration,
        added_utc: utc.into(),
        state: "queued".into(),
        crawler: None,
        explanation: Some("queued; no plan yet".into()),
        attempt: None,
        started_utc: None,
        done_run: None,
        verdict: None,
    })
}

/// What a queued plate needs, from its row.
pub fn needs_of(p: &PlateRow) -> Needs {
    Needs {
        probe: p.probe.clone(),
        standard: p.standard.clone(),
        length_mm: p.length_mm,
        width_mm: p.width_mm,
        thickness_mm: p.thickness_mm,
    }
}
