//! A delivery note as CSV (one plate per row) made into missions from a template: each row's
//! plate (id, heat, grade, size) and requirement (standard, class) written over the template's,
//! the start kept at the same distance from the start corner. Every row is checked as a mission
//! is, and a bad one is named by its line.

use crate::proto::NewPlate;
use serde::Deserialize;
use serde_yaml::Value;
use std::path::Path;

/// A row of the note. Columns beyond these are ignored; `standard` and `class` fall back to
/// the template's.
#[derive(Debug, Clone, Deserialize)]
pub struct NoteRow {
    /// The plate's id (its marking).
    pub plate_id: String,
    /// Heat (cast) number.
    pub heat_number: Option<String>,
    /// Grade.
    pub grade: Option<String>,
    /// Size, mm.
    pub length_mm: f64,
    /// See `length_mm`.
    pub width_mm: f64,
    /// See `length_mm`.
    pub thickness_mm: f64,
    /// `en10160`, `a578`, `a435`.
    pub standard: Option<String>,
    /// EN 10160 classes (`S1/E1`) or A578 level.
    pub class: Option<String>,
    /// The delivery (truck, order) it came in.
    pub delivery: Option<String>,
}

fn num(v: f64) -> Value {
    Value::Number(serde_yaml::Number::from(v))
}

/// The missions of a note.
pub fn missions(
    note: &Path,
    note_text: &str,
    template: &Path,
    template_text: &str,
) -> Result<Vec<NewPlate>, String> {
    let base: Value =
        serde_yaml::from_str(template_text).map_err(|e| format!("{}: {e}", template.display()))?;
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(note_text.as_bytes());
    let mut out = Vec::new();
    for row in r.deserialize::<NoteRow>() {
        let row = row.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            format!("{} line {line}: {e}", note.display())
        })?;
        let line = out.len() + 2;
        let mut m = base.clone();
        let old = |k: &str| m["plate"][k].as_f64().unwrap_or(0.0);
        let (old_l, old_w) = (old("length_mm"), old("width_mm"));
        let edge = m["start"]["edge"].as_str().unwrap_or("south").to_string();
        let along_old = if edge == "west" { old_w } else { old_l };
        let along_new = if edge == "west" {
            row.width_mm
        } else {
            row.length_mm
        };
        let name = format!(
            "{}-{}",
            m["name"].as_str().unwrap_or("mission"),
            row.plate_id
        );
        m["name"] = Value::String(name);
        let p = &mut m["plate"];
        p["id"] = Value::String(row.plate_id.clone());
        p["length_mm"] = num(row.length_mm);
        p["width_mm"] = num(row.width_mm);
        p["thickness_mm"] = num(row.thickness_mm);
        if let Some(h) = &row.heat_number {
            p["heat_number"] = Value::String(h.clone());
        }
        if let Some(g) = &row.grade {
            p["grade"] = Value::String(g.clone());
        }
        if let Some(d) = m["start"]["distance_to_edge_ahead_mm"].as_f64() {
            // The same distance behind the crawler as in the template.
            m["start"]["distance_to_edge_ahead_mm"] = num(d + along_new - along_old);
        }
        if let Some(s) = &row.standard {
            m["acceptance"]["standard"] = Value::String(s.clone());
        }
        if let Some(c) = &row.class {
            m["acceptance"]["class"] = Value::String(c.clone());
        }
        let text = serde_yaml::to_string(&m).map_err(|e| e.to_string())?;
        let source = format!("{} line {line}", note.display());
        planner_mission::load_str(&text, Path::new(&source)).map_err(|e| {
            format!(
                "{source} ({}, from {}): {e}",
                row.plate_id,
                template.display()
            )
        })?;
        out.push(NewPlate {
            source,
            mission_yaml: text,
            delivery: row.delivery.clone(),
        });
    }
    if out.is_empty() {
        return Err(format!(
            "{}: no plates (a header line and one row per plate)",
            note.display()
        ));
    }
    Ok(out)
}
