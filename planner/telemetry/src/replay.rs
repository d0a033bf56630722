//! Replay of a run's recording (`run.mcap`): the recorded depth frames, encoder readings and
//! probe readings become the frame source, drive and probe of a new run of the same executor,
//! localizer, fusion and controller, so that the estimates and commands can be compared tick by
//! tick with what was recorded (identical when nothing changed). A recording keeps one depth
//! image in N: the ticks with an image are localized again, the others are given the estimate
//! recorded for them, so the fusion and controller still run on every tick.

use crate::recording::{command_json, estimate_json, nanos};
use foxglove::messages::{CameraCalibration, RawImage};
use planner_exec::backends::{Backends, on_thread};
use planner_exec::telemetry::{Telemetry, Tick};
use planner_sdk::math::{Point3, Real};
use planner_sdk::{
    DepthFrame, Drive, EdgeEstimate, EdgeSide, EncoderCounts, EstimateQuality, FrameSource,
    GaugeReading, Indication, Intrinsics, Localization, LocalizationContext, Localizer,
    PluginError, Probe, Refusal, ScanSample, WheelSpeeds,
};
use prost::Message as _;
use serde_json::Value;
use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;
use thiserror::Error;

/// The estimates and commands of a run, in the recording's form (log time, JSON).
#[derive(Debug, Default)]
pub struct Collected {
    /// `/edge/estimate` messages.
    pub estimates: Vec<(u64, Value)>,
    /// `/cmd/wheels` messages.
    pub commands: Vec<(u64, Value)>,
}

/// An observer keeping what a replayed run would record on `/edge/estimate` and
/// `/cmd/wheels`, so that the comparison needs no second read of its own recording.
#[derive(Debug, Default, Clone)]
pub struct Collector(Rc<RefCell<Collected>>);

impl Collector {
    /// What was collected.
    pub fn take(&self) -> Collected {
        std::mem::take(&mut self.0.borrow_mut())
    }
}

impl Telemetry for Collector {
    fn name(&self) -> String {
        "the replay's comparison".into()
    }

    fn tick(&mut self, k: &Tick<'_>) {
        self.0
            .borrow_mut()
            .commands
            .push((nanos(k.t), command_json(k.cmd)));
    }

    fn estimate(&mut self, t: Real, leg: usize, e: Option<&EdgeEstimate>, refused: Option<&str>) {
        self.0
            .borrow_mut()
            .estimates
            .push((nanos(t), estimate_json(leg, e, refused)));
    }

    fn close(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Why a recording cannot be replayed.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// Not an MCAP file, or cut before its first message.
    #[error("not a readable recording: {0}")]
    Unreadable(String),
    /// Something replay needs is not in it.
    #[error("{0}")]
    Missing(String),
}

/// How a replay answers one of the run's localizing ticks.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// Its depth image was recorded (the index in `Recorded::frames`): localize it again.
    Recompute(usize),
    /// Its image was not recorded: the localizer's answer as recorded.
    AsRecorded(Localization),
    /// The camera gave no frame.
    NoFrame,
}

/// What a recording holds, in order.
#[derive(Debug, Default)]
pub struct Recorded {
    /// The mission file's text.
    pub mission_text: String,
    /// Depth frames with their intrinsics.
    pub frames: Vec<(Intrinsics, Vec<u16>)>,
    /// Each frame's log time, ns (as `frames`).
    pub frame_times: Vec<u64>,
    /// Each leg's start: log time, ns, its number and the side of its followed edge (none: a
    /// leg on odometry, or a recording from before legs said).
    pub legs: Vec<(u64, usize, Option<EdgeSide>)>,
    /// Encoder readings, one per tick.
    pub encoders: Vec<EncoderCounts>,
    /// Line-scan samples.
    pub scans: Vec<ScanSample>,
    /// Spot thickness readings.
    pub gauges: Vec<GaugeReading>,
    /// `/edge/estimate` messages as recorded.
    pub estimates: Vec<(u64, Value)>,
    /// How to answer each of them (as `estimates`).
    pub answers: Vec<Answer>,
    /// Some answers given as recorded are rounded (a recording from before estimates carried
    /// their SI values), so the fusion may differ in the last digits.
    pub rounded: bool,
    /// `/cmd/wheels` messages as recorded.
    pub commands: Vec<(u64, Value)>,
    /// True when the file ended without its summary (a crash or a cut).
    pub truncated: bool,
}

impl Recorded {
    /// How many localizing ticks had their image recorded.
    pub fn recomputed(&self) -> usize {
        self.answers
            .iter()
            .filter(|a| matches!(a, Answer::Recompute(_)))
            .count()
    }
}

/// The localizer's answer as `/edge/estimate` recorded it; `side` is its leg's edge, for
/// recordings whose estimates do not say. Rounded (mm and degrees back to SI) when the
/// message has no SI values; the flag says so.
fn recorded_answer(v: &Value, side: Option<EdgeSide>) -> Result<(Localization, bool), ReplayError> {
    if let Some(reason) = v["refused"].as_str() {
        return Ok((
            Localization::Refused(Refusal {
                reason: reason.to_string(),
                quality: None,
            }),
            false,
        ));
    }
    let si = |exact: &str, rounded: &str, scale: Real| -> Option<(Real, bool)> {
        v[exact]
            .as_f64()
            .map(|x| (x, false))
            .or_else(|| v[rounded].as_f64().map(|x| (x * scale, true)))
    };
    let missing = || ReplayError::Missing(format!("an estimate without its values: {v}"));
    let (e, r1) = si("parallel_distance_m", "parallel_distance_mm", 1e-3).ok_or_else(missing)?;
    let (skew, r2) = si("skew_rad", "skew_deg", (1.0 as Real).to_radians()).ok_or_else(missing)?;
    let ahead = si(
        "perpendicular_distance_m",
        "perpendicular_distance_mm",
        1e-3,
    );
    let edge_side = match v["edge_side"].as_str() {
        Some("left") => EdgeSide::Left,
        Some("right") => EdgeSide::Right,
        _ => side.ok_or_else(|| {
            ReplayError::Missing(format!("an estimate on a leg of no known edge: {v}"))
        })?,
    };
    let rounded = r1 || r2 || ahead.is_some_and(|a| a.1) || v["line_residual_m"].is_null();
    Ok((
        Localization::Estimate(EdgeEstimate {
            edge_side,
            parallel_distance: e,
            skew,
            perpendicular_distance: ahead.map(|a| a.0),
            quality: EstimateQuality {
                edge_points: v["edge_points"].as_u64().unwrap_or(0) as u32,
                line_residual: v["line_residual_m"].as_f64().unwrap_or(0.0),
                plane_residual: v["plane_residual_m"].as_f64().unwrap_or(0.0),
                missing_fraction: v["missing_fraction"].as_f64().unwrap_or(0.0),
                parallel_sigma: v["parallel_sigma_m"].as_f64().unwrap_or(0.0),
                skew_sigma: v["skew_sigma_rad"].as_f64().unwrap_or(0.0),
            },
        }),
        rounded,
    ))
}

fn f(v: &Value, k: &str) -> Result<Real, ReplayError> {
    v[k].as_f64()
        .ok_or_else(|| ReplayError::Missing(format!("a message without {k}: {v}")))
}

/// Reads a recording.
pub fn read(bytes: &[u8]) -> Result<Recorded, ReplayError> {
    let mut r = Recorded::default();
    let mut start: u64 = 0;
    // Metadata: the mission file.
    let stream = mcap::read::LinearReader::new_with_options(
        bytes,
        enumset::enum_set!(mcap::read::Options::IgnoreEndMagic),
    )
    .map_err(|e| ReplayError::Unreadable(e.to_string()))?;
    for rec in stream {
        match rec {
            Ok(mcap::records::Record::Metadata(m)) if m.name == "planner" => {
                if let Some(t) = m.metadata.get("mission_file") {
                    r.mission_text = t.clone();
                }
                // Log times count from the run's start (0 in recordings from before they said).
                start = m
                    .metadata
                    .get("start_unix_ns")
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(0);
            }
            Ok(_) => {}
            Err(_) => {
                r.truncated = true;
                break;
            }
        }
    }
    if r.mission_text.is_empty() {
        return Err(ReplayError::Missing(
            "the recording holds no mission file (not a planner run?)".into(),
        ));
    }
    let stream = mcap::MessageStream::new_with_options(
        bytes,
        enumset::enum_set!(mcap::read::Options::IgnoreEndMagic),
    )
    .map_err(|e| ReplayError::Unreadable(e.to_string()))?;
    let mut k: Option<(u32, u32, [f64; 9])> = None;
    let mut pending: Option<(u32, u32, Vec<u16>)> = None;
    // The last recorded frame not yet answered: the frame of the next estimate.
    let mut unanswered: Option<usize> = None;
    for m in stream {
        let Ok(m) = m else {
            r.truncated = true;
            break;
        };
        let json = || serde_json::from_slice::<Value>(&m.data).ok();
        // Run time, ns, as the run's own observers count it.
        let at = m.log_time.saturating_sub(start);
        match m.channel.topic.as_str() {
            "/camera/depth/image_rect_raw" => {
                pending = RawImage::decode(&m.data[..])
                    .ok()
                    .filter(|i| {
                        i.encoding == "16UC1" && i.data.len() == (2 * i.width * i.height) as usize
                    })
                    .map(|i| {
                        let px = i
                            .data
                            .chunks_exact(2)
                            .map(|b| u16::from_le_bytes([b[0], b[1]]))
                            .collect();
                        (i.width, i.height, px)
                    })
            }
            "/camera/depth/camera_info" => {
                k = CameraCalibration::decode(&m.data[..]).ok().and_then(|c| {
                    <[f64; 9]>::try_from(c.k)
                        .ok()
                        .map(|kk| (c.width, c.height, kk))
                })
            }
            "/camera/depth/units" => {
                let (Some(v), Some((w, h, px)), Some((_, _, kk))) = (json(), pending.take(), k)
                else {
                    return Err(ReplayError::Missing(
                        "a depth frame without its image or calibration".into(),
                    ));
                };
                let intr = Intrinsics {
                    width: w,
                    height: h,
                    fx: kk[0],
                    fy: kk[4],
                    ppx: kk[2],
                    ppy: kk[5],
                    depth_scale: f(&v, "depth_scale")?,
                };
                unanswered = Some(r.frames.len());
                r.frames.push((intr, px));
                r.frame_times.push(at);
            }
            "/drive/encoders" => {
                let v = json().unwrap_or_default();
                r.encoders.push(EncoderCounts {
                    left: v["left"].as_i64().unwrap_or(0),
                    right: v["right"].as_i64().unwrap_or(0),
                });
            }
            "/probe/scan" => {
                let v = json().unwrap_or_default();
                let s = &v["sample"];
                r.scans.push(ScanSample {
                    back_wall: f(s, "back_wall")?,
                    indication: match &s["indication"] {
                        Value::Null => None,
                        i => Some(Indication {
                            depth: f(i, "depth")?,
                            amplitude: f(i, "amplitude")?,
                        }),
                    },
                    thickness: s["thickness"].as_f64(),
                    coupling_lost: s["coupling_lost"].as_bool().unwrap_or(false),
                });
            }
            "/probe/gauge" => {
                let v = json().unwrap_or_default();
                r.gauges.push(GaugeReading::single(f(&v, "thickness_m")?));
            }
            "/mission/leg" => {
                let v = json().unwrap_or_default();
                let side = match v["edge_side"].as_str() {
                    Some("left") => Some(EdgeSide::Left),
                    Some("right") => Some(EdgeSide::Right),
                    _ => None,
                };
                r.legs
                    .push((at, v["leg"].as_u64().unwrap_or(0) as usize, side));
            }
            "/edge/estimate" => {
                let v = json().unwrap_or_default();
                let answer = match unanswered.take() {
                    Some(i) => Answer::Recompute(i),
                    None if v["refused"].as_str() == Some("no frame") => Answer::NoFrame,
                    None => {
                        let (l, rounded) = recorded_answer(&v, r.legs.last().and_then(|l| l.2))?;
                        r.rounded |= rounded;
                        Answer::AsRecorded(l)
                    }
                };
                r.answers.push(answer);
                r.estimates.push((at, v));
            }
            "/cmd/wheels" => r.commands.push((at, json().unwrap_or_default())),
            _ => {}
        }
    }
    Ok(r)
}

/// The recorded frames at the ticks that had them; at a tick whose image was not recorded, a
/// stand-in (the last recorded image, or a blank one) that the localizer is not shown.
pub struct ReplaySource {
    frames: Vec<(Intrinsics, Vec<u16>)>,
    steps: VecDeque<Answer>,
    current: Option<usize>,
    blank: Vec<u16>,
    fallback: Intrinsics,
}

impl ReplaySource {
    fn next_frame(&self) -> Option<usize> {
        self.steps.iter().find_map(|a| match a {
            Answer::Recompute(i) => Some(*i),
            _ => None,
        })
    }
}

impl FrameSource for ReplaySource {
    fn name(&self) -> &str {
        "replay"
    }

    fn intrinsics(&self) -> Intrinsics {
        let at = match self.steps.front() {
            Some(Answer::Recompute(i)) => Some(*i),
            _ => self.current.or(self.next_frame()),
        };
        at.map_or(self.fallback, |i| self.frames[i].0)
    }

    fn frame(&mut self, _t: Real) -> Result<Option<&[u16]>, PluginError> {
        match self.steps.pop_front() {
            Some(Answer::Recompute(i)) => {
                self.current = Some(i);
                Ok(Some(&self.frames[i].1))
            }
            Some(Answer::AsRecorded(_)) => Ok(Some(match self.current {
                Some(i) => &self.frames[i].1,
                None => {
                    let k = self.fallback;
                    self.blank.resize(k.width as usize * k.height as usize, 0);
                    &self.blank
                }
            })),
            Some(Answer::NoFrame) => Ok(None),
            None => Err(PluginError::Runtime(
                "the recording has no more frames".into(),
            )),
        }
    }
}

/// The localizer being replayed, given only the ticks whose image was recorded; the other
/// ticks are answered as the recording says.
pub struct ReplayLocalizer {
    inner: Box<dyn Localizer>,
    answers: VecDeque<Answer>,
    recomputed_last: bool,
}

impl Localizer for ReplayLocalizer {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn start(&mut self) -> Result<(), PluginError> {
        self.inner.start()
    }

    fn stop(&mut self) -> Result<(), PluginError> {
        self.inner.stop()
    }

    fn localize(
        &mut self,
        frame: &DepthFrame<'_>,
        context: &LocalizationContext<'_>,
    ) -> Result<Localization, PluginError> {
        // The source gave no frame where the recording has none, so this call is the next
        // tick that had one.
        while self.answers.front() == Some(&Answer::NoFrame) {
            self.answers.pop_front();
        }
        let answer = self.answers.pop_front();
        self.recomputed_last = matches!(answer, Some(Answer::Recompute(_)));
        match answer {
            Some(Answer::AsRecorded(l)) => Ok(l),
            _ => self.inner.localize(frame, context),
        }
    }

    fn edge_points(&self) -> &[Point3] {
        if self.recomputed_last {
            self.inner.edge_points()
        } else {
            &[]
        }
    }
}

/// The recorded encoder readings, one per tick; commands are taken and dropped.
pub struct ReplayDrive {
    encoders: VecDeque<EncoderCounts>,
}

impl Drive for ReplayDrive {
    fn name(&self) -> &str {
        "replay"
    }

    fn command(&mut self, _speeds: WheelSpeeds, _dt: Real) -> Result<(), PluginError> {
        Ok(())
    }

    fn encoders(&mut self) -> Result<EncoderCounts, PluginError> {
        self.encoders.pop_front().ok_or_else(|| {
            PluginError::Fault("the recording ends here (no more encoder readings)".into())
        })
    }

    fn stop(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
}

/// The recorded probe readings, in order.
pub struct ReplayProbe {
    scans: VecDeque<ScanSample>,
    gauges: VecDeque<GaugeReading>,
}

impl Probe for ReplayProbe {
    fn name(&self) -> &str {
        "replay"
    }

    fn sample(&mut self) -> Result<ScanSample, PluginError> {
        self.scans
            .pop_front()
            .ok_or_else(|| PluginError::Runtime("the recording has no more scan samples".into()))
    }

    fn gauge(&mut self) -> Result<GaugeReading, PluginError> {
        self.gauges
            .pop_front()
            .ok_or_else(|| PluginError::Runtime("the recording has no more gauge readings".into()))
    }
}

/// Puts the recorded inputs in place of `b`'s source, drive and probe, has `b`'s localizer
/// (what a replay re-runs) answer the ticks without a recorded image as recorded, and drops
/// the simulator's truth.
pub fn install(b: &mut Backends, r: Recorded, fallback: Intrinsics) -> Result<(), PluginError> {
    let (frames, encoders) = (r.frames, r.encoders);
    let (scans, gauges) = (r.scans, r.gauges);
    let answers: VecDeque<Answer> = r.answers.into();
    let steps = answers.clone();
    b.localizer
        .call("replay", std::time::Duration::from_secs(10), move |l| {
            let inner = std::mem::replace(l, Box::new(Unset));
            *l = Box::new(ReplayLocalizer {
                inner,
                answers,
                recomputed_last: false,
            });
        })
        .map_err(|e| PluginError::Runtime(e.to_string()))?;
    b.source = on_thread(
        "replay source",
        move || -> Box<dyn FrameSource> {
            Box::new(ReplaySource {
                frames,
                steps,
                current: None,
                blank: Vec::new(),
                fallback,
            })
        },
        |s| s.name(),
    );
    b.drive = on_thread(
        "replay drive",
        move || -> Box<dyn Drive> {
            Box::new(ReplayDrive {
                encoders: encoders.into(),
            })
        },
        |d| d.name(),
    );
    b.probe = on_thread(
        "replay probe",
        move || -> Box<dyn Probe> {
            Box::new(ReplayProbe {
                scans: scans.into(),
                gauges: gauges.into(),
            })
        },
        |p| p.name(),
    );
    b.truth = None;
    Ok(())
}

/// What stands in a localizer's place for the instant it is wrapped.
struct Unset;

impl Localizer for Unset {
    fn name(&self) -> &str {
        "unset"
    }

    fn localize(
        &mut self,
        _frame: &DepthFrame<'_>,
        _context: &LocalizationContext<'_>,
    ) -> Result<Localization, PluginError> {
        Err(PluginError::Runtime("no localizer".into()))
    }
}

/// One tick where the replay differs from the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// Run time, s.
    pub time_s: Real,
    /// Which value.
    pub field: String,
    /// As recorded.
    pub recorded: Value,
    /// As replayed.
    pub replayed: Value,
}

/// Compares two sequences of JSON messages field by field, in order.
pub fn compare(
    recorded: &[(u64, Value)],
    replayed: &[(u64, Value)],
    fields: &[&str],
) -> (usize, Vec<Difference>) {
    let mut diffs = Vec::new();
    let n = recorded.len().max(replayed.len());
    for i in 0..n {
        let (a, b) = (recorded.get(i), replayed.get(i));
        let t = a.or(b).map_or(0.0, |x| x.0 as Real / 1e9);
        for k in fields {
            let va = a.map_or(Value::String("(absent)".into()), |x| x.1[*k].clone());
            let vb = b.map_or(Value::String("(absent)".into()), |x| x.1[*k].clone());
            if va != vb {
                diffs.push(Difference {
                    time_s: t,
                    field: (*k).to_string(),
                    recorded: va,
                    replayed: vb,
                });
            }
        }
    }
    (n, diffs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// serde_json's fast float parser can land one ulp off; replay compares what it computes in
    /// memory with what it reads back from the file, so the two must agree to the bit.
    #[test]
    fn recorded_numbers_read_back_to_the_same_bits() {
        let mut x = 0.1234567890123f64;
        for _ in 0..10_000 {
            x = (x * 7.3 + 0.37).fract() * 400.0;
            let v = command_json((x / 1e3, -x / 7e3));
            let back: Value = serde_json::from_str(&v.to_string()).unwrap();
            assert_eq!(back, v, "{x:e}");
        }
    }
}
