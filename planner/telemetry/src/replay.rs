//! Replay of a run's recording (`run.mcap`): the recorded depth frames, encoder readings and
//! probe readings become the frame source, drive and probe of a new run of the same executor,
//! localizer, fusion and controller, so that the estimates and commands can be compared tick by
//! tick with what was recorded (identical when nothing changed).

use crate::recording::{command_json, estimate_json, nanos};
use foxglove::messages::{CameraCalibration, RawImage};
use planner_exec::backends::{Backends, on_thread};
use planner_exec::telemetry::{Telemetry, Tick};
use planner_sdk::math::Real;
use planner_sdk::{
    Drive, EdgeEstimate, EdgeSide, EncoderCounts, FrameSource, GaugeReading, Indication,
    Intrinsics, PluginError, Probe, ScanSample, WheelSpeeds,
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
    /// `/cmd/wheels` messages as recorded.
    pub commands: Vec<(u64, Value)>,
    /// True when the file ended without its summary (a crash or a cut).
    pub truncated: bool,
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
                });
            }
            "/probe/gauge" => {
                let v = json().unwrap_or_default();
                r.gauges.push(GaugeReading {
                    thickness: f(&v, "thickness_m")?,
                });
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
            "/edge/estimate" => r.estimates.push((at, json().unwrap_or_default())),
            "/cmd/wheels" => r.commands.push((at, json().unwrap_or_default())),
            _ => {}
        }
    }
    Ok(r)
}

/// The recorded frames, in order.
pub struct ReplaySource {
    frames: VecDeque<(Intrinsics, Vec<u16>)>,
    current: Option<(Intrinsics, Vec<u16>)>,
    fallback: Intrinsics,
}

impl FrameSource for ReplaySource {
    fn name(&self) -> &str {
        "replay"
    }

    fn intrinsics(&self) -> Intrinsics {
        self.frames
            .front()
            .map(|f| f.0)
            .or(self.current.as_ref().map(|c| c.0))
            .unwrap_or(self.fallback)
    }

    fn frame(&mut self, _t: Real) -> Result<Option<&[u16]>, PluginError> {
        self.current = self.frames.pop_front();
        match &self.current {
            Some((_, px)) => Ok(Some(px)),
            None => Err(PluginError::Runtime(
                "the recording has no more frames".into(),
            )),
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

/// Puts the recorded inputs in place of `b`'s source, drive and probe (the localizer stays:
/// it is what a replay re-runs), and drops the simulator's truth.
pub fn install(b: &mut Backends, r: Recorded, fallback: Intrinsics) {
    let (frames, encoders) = (r.frames, r.encoders);
    let (scans, gauges) = (r.scans, r.gauges);
    b.source = on_thread(
        "replay source",
        move || -> Box<dyn FrameSource> {
            Box::new(ReplaySource {
                frames: frames.into(),
                current: None,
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
