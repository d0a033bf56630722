//! Inspection results: the run's scan samples grouped into sized indications
//! ([`indications`]), evaluated against the required standard ([`acceptance`], with every rule
//! as data with its source and confidence in [`rules`]), and the thickness gauges summarised.
//! A verdict that rests on a rule not verified against the standard's text says so.

pub mod acceptance;
pub mod coverage;
pub mod export;
pub mod indications;
pub mod run_folder;
pub mod scanned;

pub use planner_standards::{Criteria, Requirement, rules};

use acceptance::AstmLevel;
use indications::{Indication, Sample, Sizing};
use planner_plan::plan::Plan;
use planner_records::evaluation as docs;
use planner_sdk::math::Real;
use run_folder::RunFile;
use serde::Serialize;

/// One gauge reading for the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reading {
    /// Gauge label.
    pub id: String,
    /// Plate X, m.
    pub x: Real,
    /// Plate Y, m.
    pub y: Real,
    /// Thickness, m.
    pub thickness: Real,
}

/// Thickness summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Thickness {
    /// Least reading, mm, and where (plate mm).
    pub min_mm: Real,
    /// Where the least reading is, plate X and Y, mm.
    pub min_at_mm: (Real, Real),
    /// Mean, mm.
    pub mean_mm: Real,
    /// Readings outside the tolerance: id and value, mm.
    pub out_of_tolerance: Vec<(String, Real)>,
}

/// The evaluation of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// The sized indications.
    pub indications: Vec<Indication>,
    /// EN 10160 classes, when that standard is required.
    pub en10160: Option<acceptance::En10160>,
    /// The ASTM result, when an ASTM level is required.
    pub astm: Option<acceptance::Astm>,
    /// What was required, e.g. `EN 10160 S2/E3` or `ASTM A578 level B`.
    pub required: String,
    /// The verdict, its reasons and its words.
    pub verdict: Verdict,
    /// Each zone as scanned against what the standard requires.
    pub zones: Vec<scanned::ZoneScan>,
    /// Why the mission's pattern is not the standard's, if it is not.
    pub pattern_mismatch: Option<String>,
    /// The rules applied.
    pub rules: Vec<&'static rules::Rule>,
    /// Gauges.
    pub thickness: Option<Thickness>,
    /// Coverage per m² of body and per metre of edge band.
    pub coverage: coverage::StandardCoverage,
    /// Per indication (in order): `reject` (breaks the requirement on its own or in a pair),
    /// `counted` (counted towards the class's density limit) or `record`.
    pub dispositions: Vec<&'static str>,
}

/// What the evaluation can say of the plate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Scanned as the standard requires, and nothing found that fails it.
    Meets,
    /// An indication was found that fails it, whatever else was scanned.
    DoesNotMeet,
    /// Not scanned as the standard requires (or the run stopped): no verdict.
    NotEvaluated,
}

impl Status {
    /// `meets`, `does-not-meet`, `not-evaluated`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Meets => "meets",
            Status::DoesNotMeet => "does-not-meet",
            Status::NotEvaluated => "not-evaluated",
        }
    }

    /// The verdict's first words for people, before the requirement: `MEETS`, `DOES NOT MEET`,
    /// `NOT EVALUATED against`.
    pub fn headline(self) -> &'static str {
        match self {
            Status::Meets => "MEETS",
            Status::DoesNotMeet => "DOES NOT MEET",
            Status::NotEvaluated => "NOT EVALUATED against",
        }
    }
}

/// The verdict on the plate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// What it is.
    pub status: Status,
    /// Why the plate is not evaluated (empty otherwise), each for people.
    pub reasons: Vec<String>,
    /// In words, with the rules' confidence.
    pub text: String,
}

/// What each indication means for the requirement.
fn dispositions(
    indications: &[Indication],
    req: &Requirement,
    thickness: Real,
) -> Vec<&'static str> {
    match req {
        Requirement::En10160 { body, edge, .. } => {
            let b = rules::EN10160_BODY.iter().find(|c| c.name == body);
            let e = rules::EN10160_EDGE.iter().find(|c| c.name == edge);
            indications
                .iter()
                .map(|i| match (i.zone, b, e) {
                    (planner_plan::pattern::Zone::Body, Some(c), _) => {
                        let a = i.area * 1e6;
                        if a > c.reject_above_mm2 {
                            "reject"
                        } else if a >= c.count_from_mm2 {
                            "counted"
                        } else {
                            "record"
                        }
                    }
                    (planner_plan::pattern::Zone::Edge(_), _, Some(c)) => {
                        let (len, a) = (i.length() * 1e3, i.area * 1e6);
                        if len > c.max_length_mm || a > c.max_area_mm2 {
                            "reject"
                        } else if len >= c.count_from_mm {
                            "counted"
                        } else {
                            "record"
                        }
                    }
                    _ => "record",
                })
                .collect()
        }
        Requirement::Astm(level) => indications
            .iter()
            .map(|i| {
                let alone = acceptance::astm(std::slice::from_ref(i), *level, thickness);
                let in_pair = *level == AstmLevel::A578B
                    && indications.iter().any(|j| {
                        j.id != i.id
                            && !acceptance::astm(&[i.clone(), j.clone()], *level, thickness)
                                .accepted
                    });
                if !alone.accepted || in_pair {
                    "reject"
                } else {
                    "record"
                }
            })
            .collect(),
    }
}

/// Evaluates a run's samples and gauges against `criteria` for the plan's plate: what was found,
/// and what was scanned as the standard requires.
pub fn evaluate(
    plan: &Plan,
    criteria: &Criteria,
    samples: &[Sample],
    spacing: Real,
    gauges: &[Reading],
) -> Evaluation {
    let m = &plan.mission;
    let sizing = Sizing {
        footprint: m.probe.footprint_width,
        spacing,
        complete_loss: criteria.complete_loss,
        plate: (m.plate.length, m.plate.width, m.pattern.edge_band),
        beam: m.probe.beam,
        thickness: m.plate.thickness,
        gate: m.probe.gate,
        group_within: criteria.group_within,
    };
    let indications = indications::group(samples, &sizing);
    let (mut en, mut astm_result) = (None, None);
    let mut applied: Vec<&'static rules::Rule> = Vec::new();
    let (required, meets) = match &criteria.requirement {
        Requirement::En10160 {
            body,
            edge,
            counting,
            window,
        } => {
            let r = acceptance::en10160(
                &indications,
                m.plate.length,
                m.plate.width,
                *counting,
                *window,
            );
            let rank_b = |c: Option<&str>| {
                c.and_then(|c| rules::EN10160_BODY.iter().position(|k| k.name == c))
            };
            let rank_e = |c: Option<&str>| {
                c.and_then(|c| rules::EN10160_EDGE.iter().position(|k| k.name == c))
            };
            let ok = rank_b(r.body_class) >= rank_b(Some(body))
                && rank_b(r.body_class).is_some()
                && rank_e(r.edge_class) >= rank_e(Some(edge))
                && rank_e(r.edge_class).is_some();
            applied.extend(rules::rule("en10160-body"));
            applied.extend(rules::rule("en10160-edge"));
            en = Some(r);
            (format!("EN 10160 {body}/{edge}"), ok)
        }
        Requirement::Astm(level) => {
            let r = acceptance::astm(&indications, *level, m.plate.thickness);
            applied.extend(rules::rule(level.rule_id()));
            let ok = r.accepted;
            astm_result = Some(r);
            let name = match level {
                AstmLevel::A578A => "ASTM A578 level A",
                AstmLevel::A578B => "ASTM A578 level B",
                AstmLevel::A578C => "ASTM A578 level C",
                AstmLevel::A435 => "ASTM A435",
            };
            (name.to_string(), ok)
        }
    };
    applied.extend(rules::rule(scanned::rule_id(&criteria.requirement)));
    let met = classes_met(en.as_ref());
    let zones = scanned::zones(plan, samples, spacing, criteria.complete_loss);
    let pattern_mismatch =
        scanned::pattern_mismatch(&criteria.requirement, &m.pattern.pattern, m.plate.thickness);
    let thickness = (!gauges.is_empty()).then(|| {
        let min = gauges
            .iter()
            .min_by(|a, b| a.thickness.total_cmp(&b.thickness))
            .expect("not empty");
        let nominal = m.plate.thickness;
        Thickness {
            min_mm: min.thickness * 1e3,
            min_at_mm: (min.x * 1e3, min.y * 1e3),
            mean_mm: gauges.iter().map(|g| g.thickness).sum::<Real>() / gauges.len() as Real * 1e3,
            out_of_tolerance: gauges
                .iter()
                .filter(|g| {
                    g.thickness < nominal - criteria.tolerance.0 - 1e-12
                        || g.thickness > nominal + criteria.tolerance.1 + 1e-12
                })
                .map(|g| (g.id.clone(), g.thickness * 1e3))
                .collect(),
        }
    });
    let coverage = coverage::measure(
        samples,
        m.probe.footprint_width,
        spacing,
        criteria.complete_loss,
        (m.plate.length, m.plate.width, m.pattern.edge_band),
    );
    let dispositions = dispositions(&indications, &criteria.requirement, m.plate.thickness);
    let mut reasons: Vec<String> = pattern_mismatch.iter().cloned().collect();
    reasons.extend(zones.iter().filter_map(|z| z.reason()));
    // An area the run did not measure is never judged acceptable; one already rejectable on
    // what was measured still rejects.
    reasons.extend(
        indications
            .iter()
            .zip(&dispositions)
            .filter(|(i, d)| i.size == indications::Size::OneLine && **d != "reject")
            .map(|(i, _)| {
                format!(
                    "indication {} at ({:.0}, {:.0}) mm was seen on one line only: its width across the line was not measured",
                    i.id,
                    i.x * 1e3,
                    i.y * 1e3
                )
            }),
    );
    let mut e = Evaluation {
        dispositions,
        coverage,
        indications,
        en10160: en,
        astm: astm_result,
        verdict: Verdict {
            status: if !meets {
                Status::DoesNotMeet
            } else if reasons.is_empty() {
                Status::Meets
            } else {
                Status::NotEvaluated
            },
            reasons,
            text: String::new(),
        },
        zones,
        pattern_mismatch,
        required,
        rules: applied,
        thickness,
    };
    e.verdict.text = e.words(&met);
    e
}

/// The EN 10160 classes an evaluation met, for its verdict's words (nothing for ASTM).
fn classes_met(en: Option<&acceptance::En10160>) -> String {
    en.map_or(String::new(), |r| {
        format!(
            " (highest classes met: body {}, edge {})",
            r.body_class.unwrap_or("below S0"),
            r.edge_class.unwrap_or("below E0")
        )
    })
}

impl Evaluation {
    /// Whether the plate meets the requirement.
    pub fn meets(&self) -> bool {
        self.verdict.status == Status::Meets
    }

    /// Whether a rule applied is recalled rather than verified against the standard's text:
    /// the verdict is then indicative, not a certification.
    pub fn indicative(&self) -> bool {
        self.rules
            .iter()
            .any(|r| r.confidence != rules::Confidence::Verified)
    }

    /// The indications that break the requirement.
    pub fn rejectable(&self) -> usize {
        self.dispositions.iter().filter(|d| **d == "reject").count()
    }

    /// Marks gauges whose dwell gave no reading the run may claim (`(id, why)`): the plate's
    /// thickness there was not measured, so it is not said to meet the requirement.
    pub fn gauges_not_measured(&mut self, missing: &[(&str, &str)]) {
        if missing.is_empty() {
            return;
        }
        let v = &mut self.verdict;
        for (id, why) in missing {
            v.reasons
                .push(format!("gauge {id} was not measured ({why})"));
        }
        if v.status == Status::Meets {
            v.status = Status::NotEvaluated;
        }
        let met = classes_met(self.en10160.as_ref());
        self.verdict.text = self.words(&met);
    }

    /// Marks the evaluation of a run that stopped before its end: a plate is never accepted on
    /// a partial scan, whatever the part scanned shows; an indication found that fails still
    /// fails it.
    pub fn incomplete(&mut self, why: &str) {
        let v = &mut self.verdict;
        v.reasons
            .insert(0, format!("the inspection stopped before its end ({why})"));
        if v.status == Status::Meets {
            v.status = Status::NotEvaluated;
        }
        let met = match &self.en10160 {
            Some(r) if v.status == Status::DoesNotMeet => format!(
                " (on the part scanned, highest classes met: body {}, edge {})",
                r.body_class.unwrap_or("below S0"),
                r.edge_class.unwrap_or("below E0")
            ),
            _ => String::new(),
        };
        self.verdict.text = self.words(&met);
    }

    /// The verdict in words: what it is, then why (`met` adds the classes met).
    fn words(&self, met: &str) -> String {
        let caveat = if self.indicative() {
            "; indicative only: the rules applied are recalled, not verified against the standard's text, so this is not a certification"
        } else {
            ""
        };
        let req = &self.required;
        match self.verdict.status {
            Status::Meets => format!("Meets {req}{met}{caveat}"),
            Status::DoesNotMeet => format!("Does not meet {req}{met}{caveat}"),
            Status::NotEvaluated => format!(
                "Not evaluated against {req}: {}; no rejectable indication in the scanned {:.1} % of the plate{caveat}",
                self.verdict.reasons.join("; "),
                self.coverage.plate * 100.0
            ),
        }
    }
}

/// A value serialised as its name (`a578-b`, `recalled`).
fn name_of(v: impl Serialize) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        other => format!("{other:?}"),
    }
}

/// The evaluation as written to `evaluation.json`: millimetres, mm², percent, rounded as
/// written.
pub fn document(e: &Evaluation) -> docs::EvaluationDoc {
    let r1 = |v: Real| (v * 10.0).round() / 10.0;
    let pct = |f: Real| (f * 1000.0).round() / 10.0;
    let failures = |f: &[(&str, String)]| {
        f.iter()
            .map(|(c, w)| docs::FailureDoc {
                class: c.to_string(),
                why: w.clone(),
            })
            .collect()
    };
    let c = &e.coverage;
    docs::EvaluationDoc {
        format: planner_records::EVALUATION_FORMAT.into(),
        required: e.required.clone(),
        verdict: docs::VerdictDoc {
            status: e.verdict.status.name().into(),
            reasons: e.verdict.reasons.clone(),
            text: e.verdict.text.clone(),
        },
        zones: e
            .zones
            .iter()
            .map(|z| docs::ZoneDoc {
                zone: z.zone.name(),
                status: name_of(z.status),
                lines: z.lines,
                required_mm: r1(z.required * 1e3),
                scanned_mm: r1(z.scanned * 1e3),
                gaps: z
                    .gaps
                    .iter()
                    .map(|g| docs::GapDoc {
                        line: g.line,
                        along: if g.along_x { "X" } else { "Y" }.into(),
                        from_mm: r1(g.from * 1e3),
                        to_mm: r1(g.to * 1e3),
                    })
                    .collect(),
            })
            .collect(),
        indications: e
            .indications
            .iter()
            .map(|i| docs::IndicationDoc {
                id: i.id,
                x_mm: r1(i.x * 1e3),
                y_mm: r1(i.y * 1e3),
                extent_x_mm: r1(i.extent_x * 1e3),
                extent_y_mm: r1(i.extent_y * 1e3),
                area_mm2: r1(i.area * 1e6),
                depth_mm: i.depth.map(|d| r1(d * 1e3)),
                amplitude_percent: r1(i.amplitude * 100.0),
                back_wall_loss_percent: r1(i.back_wall_loss_percent),
                complete_loss: i.complete_loss,
                zone: i.zone.name(),
                samples: i.samples,
                sizing: i.size.name().into(),
                equivalent_reflector_mm: match i.size {
                    indications::Size::SmallerThanBeam {
                        equivalent_reflector,
                    } => Some(r1(equivalent_reflector * 1e3)),
                    _ => None,
                },
                disposition: e
                    .dispositions
                    .get(i.id - 1)
                    .copied()
                    .unwrap_or("record")
                    .into(),
            })
            .collect(),
        en10160: e.en10160.as_ref().map(|r| docs::En10160Doc {
            body_class_met: r.body_class.map(String::from),
            edge_class_met: r.edge_class.map(String::from),
            worst_square: r.worst_square.map(|s| docs::SquareDoc {
                x_mm: r1(s.x * 1e3),
                y_mm: r1(s.y * 1e3),
                count: s.count,
            }),
            body_failures: failures(&r.body_failures),
            edge_failures: failures(&r.edge_failures),
        }),
        astm: e.astm.as_ref().map(|a| docs::AstmDoc {
            level: name_of(a.level),
            circle_mm: r1(a.circle_mm),
            accepted: a.accepted,
            findings: a.findings.clone(),
        }),
        rules: e
            .rules
            .iter()
            .map(|r| docs::RuleDoc {
                id: r.id.into(),
                source: r.source.into(),
                statement: r.statement.into(),
                confidence: name_of(r.confidence),
            })
            .collect(),
        coverage: docs::CoverageDoc {
            basis: c.basis.into(),
            plate_percent: pct(c.plate),
            body_percent: pct(c.body),
            body_per_m2: c
                .body_cells
                .iter()
                .map(|k| docs::CellDoc {
                    x_mm: r1(k.x * 1e3),
                    y_mm: r1(k.y * 1e3),
                    percent: pct(k.fraction),
                })
                .collect(),
            edge_bands_per_m: c
                .edge_metres
                .iter()
                .map(|(edge, cells)| docs::EdgeBandDoc {
                    edge: edge.name().into(),
                    percent: cells.iter().map(|k| pct(k.fraction)).collect(),
                })
                .collect(),
            coupling_lost: docs::CouplingLostDoc {
                samples: c.coupling_lost.len(),
                at_mm: c
                    .coupling_lost
                    .iter()
                    .take(50)
                    .map(|(x, y)| [r1(x * 1e3), r1(y * 1e3)])
                    .collect(),
            },
        },
        thickness: e.thickness.as_ref().map(|t| docs::ThicknessDoc {
            min_mm: (t.min_mm * 1000.0).round() / 1000.0,
            min_at_mm: [r1(t.min_at_mm.0), r1(t.min_at_mm.1)],
            mean_mm: (t.mean_mm * 1000.0).round() / 1000.0,
            out_of_tolerance: t
                .out_of_tolerance
                .iter()
                .map(|(id, v)| docs::GaugeValueDoc {
                    id: id.clone(),
                    thickness_mm: *v,
                })
                .collect(),
        }),
    }
}

/// Evaluates the records in a run folder (`planner report`, after the run).
pub fn evaluate_folder(
    plan: &Plan,
    criteria: &Criteria,
    folder: &run_folder::RunFolder,
) -> Result<(Evaluation, Vec<Reading>), run_folder::RecordError> {
    use planner_records::journal::current_rows;
    use planner_records::rows::{GaugeRow, ScanRow};
    // A resumed run stands by the second pass of the leg it was interrupted in.
    let scans = current_rows::<ScanRow>(folder, RunFile::Scans)?;
    let gauges = current_rows::<GaugeRow>(folder, RunFile::Gauges)?;
    let scans: Vec<ScanRow> = scans.into_iter().map(|(_, r)| r).collect();
    let gauges: Vec<GaugeRow> = gauges.into_iter().map(|(_, r)| r).collect();
    evaluate_rows(plan, criteria, folder, &scans, &gauges)
}

/// Evaluates a run from the rows it holds (`planner run`, as it ends: nothing read back).
pub fn evaluate_rows(
    plan: &Plan,
    criteria: &Criteria,
    folder: &run_folder::RunFolder,
    scans: &[planner_records::rows::ScanRow],
    gauges: &[planner_records::rows::GaugeRow],
) -> Result<(Evaluation, Vec<Reading>), run_folder::RecordError> {
    let samples = run_folder::samples_of(scans, folder)?;
    let readings: Vec<Reading> = gauges.iter().filter_map(run_folder::reading).collect();
    let spacing = plan.mission.control.sample_spacing();
    let mut e = evaluate(plan, criteria, &samples, spacing, &readings);
    let missing: Vec<(&str, &str)> = gauges
        .iter()
        .filter(|g| g.thickness_mm.is_none())
        .map(|g| (g.id.as_str(), g.rejected.as_deref().unwrap_or("no reading")))
        .collect();
    e.gauges_not_measured(&missing);
    Ok((e, readings))
}

/// Writes the evaluation's files into a run folder (or a revision's): `evaluation.json`,
/// `indications.csv`, `gauges-grid.csv` and `report.json`; `date_utc` is the inspection's.
pub fn write_files(
    plan: &planner_plan::plan::Plan,
    criteria: &Criteria,
    e: &Evaluation,
    readings: &[Reading],
    folder: &run_folder::RunFolder,
    date_utc: &str,
    revision: docs::RevisionDoc,
) -> std::io::Result<()> {
    let evaluation = document(e);
    planner_records::document::write(&folder.path(RunFile::Evaluation), &evaluation)?;
    planner_records::document::write_whole(
        &folder.path(RunFile::Indications),
        export::indications_csv(e).as_bytes(),
    )?;
    planner_records::document::write_whole(
        &folder.path(RunFile::GaugeGrid),
        export::gauge_grid_csv(plan, readings, criteria).as_bytes(),
    )?;
    planner_records::document::write(
        &folder.path(RunFile::ReportJson),
        &export::report_document(plan, evaluation, date_utc, revision),
    )
}
