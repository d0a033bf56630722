//! The ROS 2 bridge (cargo feature `ros2`): the run published on ROS 2's own middleware, DDS
//! (RustDDS through `ros2-client`), with no ROS install, as a node `/planner` any ROS 2 tool
//! sees: `/tf` and `/tf_static` (REP 105: `plate` → `odom` → `base_link` →
//! `camera_depth_optical_frame`, `base_link_truth` in simulation), the depth image and its
//! camera info, the localizer's edge points (`sensor_msgs/PointCloud2`), `/odom`
//! (`nav_msgs/Odometry`), `/diagnostics` (the localizer, the drive, the probe and the mission),
//! `/planner/mission_state`, the plan, the plate and the gauges (latched) and `/rosout`; it
//! takes `start`, `stop` and `estop` on `/planner/command`.
//!
//! It is one more observer of the run ([`Telemetry`]): the control loop hands it what it hands
//! the recording. Publishing never waits (a full queue drops the sample), so a slow or absent
//! subscriber cannot hold the crawler up.

mod commands;
mod convert;
mod diagnostics;
pub mod msg;
mod plan;

pub use convert::camera_info;

use commands::listen;
use convert::{diagonal, optical, planar, stamped};
use diagnostics::{Component, Counts, DRIVE, LOCALIZER, MISSION, PROBE};
use msg::{
    CameraInfo, DiagnosticArray, DiagnosticStatus, Header, Image, Log, Odometry, Path, PointCloud2,
    PolygonStamped, PoseWithCovariance, Quaternion, StringMsg, TFMessage, Time, Transform,
    TwistWithCovariance, Typed, Vector3,
};
use planner_exec::telemetry::{
    Level, MissionState, Phase, Telemetry, Tick, depth_bytes, drive_text,
};
use planner_exec::{Part, RunOptions};
use planner_plan::plan::{Plan, PlannedLeg};
use planner_sdk::math::{Point3, Real};
use planner_sdk::{DriveStatus, EdgeEstimate, EncoderCounts, Intrinsics, Pose2, ScanSample};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// The topic commands arrive on (`std_msgs/String`: `start`, `stop`, `estop`).
pub const COMMAND_TOPIC: &str = "/planner/command";
/// The latched mission state (`std_msgs/String`, JSON).
pub const STATE_TOPIC: &str = "/planner/mission_state";
/// Diagnostics go out once a second of run time, and at once when a level changes.
const DIAGNOSTICS_PERIOD: Real = 1.0;

/// Why the bridge could not start.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// The DDS participant, a topic, a publisher or the subscription could not be made.
    #[error("ROS 2 (DDS domain {domain}): cannot create {what}: {cause}")]
    Create {
        /// The domain id.
        domain: u16,
        /// What was being made.
        what: String,
        /// The middleware's reason.
        cause: String,
    },
    /// A domain id outside DDS's range.
    #[error("ROS 2: domain id {0} is out of range (0 to 232)")]
    Domain(u32),
    /// `ROS_DOMAIN_ID` set to something that is not a number.
    #[error("ROS 2: ROS_DOMAIN_ID={0:?} is not a domain id (a number from 0 to 232)")]
    DomainEnv(String),
}

/// How the bridge joins the ROS 2 graph.
#[derive(Debug, Clone)]
pub struct Ros2Options {
    /// The DDS domain (ROS_DOMAIN_ID).
    pub domain_id: u16,
    /// Nanoseconds since the Unix epoch at run time 0: stamps are this plus the run's clock.
    pub epoch_ns: i64,
}

impl Ros2Options {
    /// The domain from `ROS_DOMAIN_ID` (0 when unset), stamps from the system clock now.
    pub fn from_env() -> Result<Ros2Options, Ros2Error> {
        let domain = match std::env::var("ROS_DOMAIN_ID") {
            Ok(v) if !v.trim().is_empty() => v
                .trim()
                .parse::<u32>()
                .map_err(|_| Ros2Error::DomainEnv(v.clone()))?,
            _ => 0,
        };
        Ok(Ros2Options {
            domain_id: checked_domain(domain)?,
            epoch_ns: now_ns(),
        })
    }
}

/// A domain id DDS accepts (its port mapping stops at 232).
pub fn checked_domain(d: u32) -> Result<u16, Ros2Error> {
    if d <= 232 {
        Ok(d as u16)
    } else {
        Err(Ros2Error::Domain(d))
    }
}

pub(crate) fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

/// QoS of the streams: reliable, never blocking, the last `depth` kept.
fn stream(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// QoS of latched topics (`/tf_static`, the mission state, `/rosout`): late joiners get them.
fn latched(depth: usize) -> QosProfile {
    stream(depth).durability(Durability::TransientLocal)
}

fn failed(domain: u16, what: &str, cause: &dyn std::fmt::Display) -> Ros2Error {
    Ros2Error::Create {
        domain,
        what: what.to_string(),
        cause: cause.to_string(),
    }
}

fn topic<M: Typed>(
    node: &mut Node,
    domain: u16,
    name: &str,
    qos: QosProfile,
) -> Result<ros2_client::dds::rustdds::Topic, Ros2Error> {
    let parsed = Name::parse(name).map_err(|e| failed(domain, name, &e))?;
    node.create_topic(&parsed, MessageTypeName::new(M::TYPE.0, M::TYPE.1), &qos)
        .map_err(|e| failed(domain, name, &e))
}

fn publisher<M: Serialize + Typed>(
    node: &mut Node,
    domain: u16,
    name: &str,
    qos: QosProfile,
) -> Result<Publisher<M>, Ros2Error> {
    let t = topic::<M>(node, domain, name, qos.clone())?;
    node.create_publisher(&t, Some(qos))
        .map_err(|e| failed(domain, name, &e))
}

/// The running bridge.
pub struct Bridge {
    domain: u16,
    epoch_ns: i64,
    tf: Publisher<TFMessage>,
    tf_static: Publisher<TFMessage>,
    image: Publisher<Image>,
    info: Publisher<CameraInfo>,
    points: Publisher<PointCloud2>,
    odom: Publisher<Odometry>,
    diagnostics: Publisher<DiagnosticArray>,
    state: Publisher<StringMsg>,
    rosout: Publisher<Log>,
    /// The plan's latched topics, kept so that late subscribers still get them.
    plan_topics: (
        Publisher<Path>,
        Publisher<PolygonStamped>,
        Publisher<PointCloud2>,
    ),
    commands: Option<(Arc<AtomicBool>, JoinHandle<()>)>,
    components: [Component; 4],
    last_diagnostics: Option<Real>,
    last_pose: Option<(Real, Pose2)>,
    counts: Counts,
    dropped: u64,
    // Declared last, so dropped after the publishers that need them.
    _node: Node,
    _context: Context,
}

/// The names of the plugins in the run, for the diagnostics' hardware ids.
pub struct Plugins<'a> {
    /// The localizer.
    pub localizer: &'a str,
    /// The drive.
    pub drive: &'a str,
    /// The probe.
    pub probe: &'a str,
}

impl Bridge {
    /// Joins the ROS 2 graph as `/planner`, publishes the static camera transform, and listens
    /// for commands, which turn `switches` (start, stop, e-stop).
    pub fn start(
        plan: &Plan,
        plugins: &Plugins<'_>,
        opts: &Ros2Options,
        switches: &RunOptions,
    ) -> Result<Bridge, Ros2Error> {
        let domain = opts.domain_id;
        let context = Context::with_options(ContextOptions::new().domain_id(domain))
            .map_err(|e| failed(domain, "the DDS participant", &e))?;
        let mut node = context
            .new_node(
                NodeName::new("/", "planner").expect("a valid node name"),
                NodeOptions::new(),
            )
            .map_err(|e| failed(domain, "the node /planner", &e))?;
        let n = &mut node;
        let tf = publisher(n, domain, "/tf", stream(100))?;
        let tf_static = publisher(n, domain, "/tf_static", latched(1))?;
        let image = publisher(n, domain, "/camera/depth/image_rect_raw", stream(2))?;
        let info = publisher(n, domain, "/camera/depth/camera_info", stream(2))?;
        let points = publisher(n, domain, "/edge/points", stream(2))?;
        let odom = publisher(n, domain, "/odom", stream(10))?;
        let diagnostics = publisher(n, domain, "/diagnostics", stream(10))?;
        let state = publisher(n, domain, STATE_TOPIC, latched(1))?;
        let rosout = publisher(n, domain, "/rosout", latched(100))?;
        let plan_topics = (
            publisher(n, domain, "/planner/plan", latched(1))?,
            publisher(n, domain, "/planner/plate", latched(1))?,
            publisher(n, domain, "/planner/gauges", latched(1))?,
        );
        let sub: Subscription<StringMsg> = {
            let t = topic::<StringMsg>(n, domain, COMMAND_TOPIC, stream(10))?;
            n.create_subscription(&t, Some(stream(10)))
                .map_err(|e| failed(domain, COMMAND_TOPIC, &e))?
        };
        let answer = publisher(n, domain, "/rosout", latched(100))?;
        let quit = Arc::new(AtomicBool::new(false));
        let listener = {
            let (quit, switches) = (quit.clone(), switches.clone());
            std::thread::Builder::new()
                .name("ros2-commands".into())
                .spawn(move || listen(sub, answer, &switches, &quit))
                .map_err(|e| failed(domain, "the command listener", &e))?
        };
        let mount = &plan.mission.crawler.camera.mount;
        let statics = TFMessage {
            transforms: vec![stamped(
                Time::from_nanos(opts.epoch_ns),
                "base_link",
                "camera_depth_optical_frame",
                Transform {
                    translation: Vector3 {
                        x: mount.position.x,
                        y: mount.position.y,
                        z: mount.position.z,
                    },
                    rotation: optical(mount),
                },
            )],
        };
        let mut b = Bridge {
            domain,
            epoch_ns: opts.epoch_ns,
            tf,
            tf_static,
            image,
            info,
            points,
            odom,
            diagnostics,
            state,
            rosout,
            plan_topics,
            commands: Some((quit, listener)),
            components: [
                Component::new("localizer", plugins.localizer),
                Component::new("drive", plugins.drive),
                Component::new("probe", plugins.probe),
                Component::new("mission", &plan.mission.name),
            ],
            last_diagnostics: None,
            last_pose: None,
            counts: Counts::default(),
            dropped: 0,
            _node: node,
            _context: context,
        };
        b.send(|s| s.tf_static.publish(statics).is_ok());
        let on_plate = b.header(0.0, "plate");
        let (path, outline, gauges) = (
            plan::path(plan, &on_plate),
            plan::plate(plan, &on_plate),
            plan::gauges(plan, &on_plate),
        );
        b.send(|s| s.plan_topics.0.publish(path).is_ok());
        b.send(|s| s.plan_topics.1.publish(outline).is_ok());
        b.send(|s| s.plan_topics.2.publish(gauges).is_ok());
        Ok(b)
    }

    /// The DDS domain the bridge is on.
    pub fn domain(&self) -> u16 {
        self.domain
    }

    fn stamp(&self, t: Real) -> Time {
        Time::from_nanos(self.epoch_ns + (t.max(0.0) * 1e9).round() as i64)
    }

    fn header(&self, t: Real, frame: &str) -> Header {
        Header {
            stamp: self.stamp(t),
            frame_id: frame.into(),
        }
    }

    /// Publishes; a sample the middleware could not take is counted, never waited for.
    fn send(&mut self, f: impl FnOnce(&Self) -> bool) {
        if !f(self) {
            self.dropped += 1;
        }
    }

    fn publish_diagnostics(&mut self, t: Real) {
        self.last_diagnostics = Some(t);
        let dropped = self.dropped.to_string();
        self.components[MISSION].set("dropped_samples", dropped);
        let msg = DiagnosticArray {
            header: self.header(t, ""),
            status: self.components.iter().map(Component::status).collect(),
        };
        self.send(|s| s.diagnostics.publish(msg).is_ok());
    }

    /// Ends the command listener (once; later calls do nothing).
    fn stop_listening(&mut self) {
        if let Some((quit, listener)) = self.commands.take() {
            quit.store(true, Ordering::Relaxed);
            let _ = listener.join();
        }
    }

    /// Sets a component's level and message; a change of level goes out at once.
    fn standing(&mut self, t: Real, which: usize, level: u8, message: String) {
        let c = &mut self.components[which];
        let changed = c.level != level;
        c.level = level;
        c.message = message;
        if changed {
            self.publish_diagnostics(t);
        }
    }
}

impl Telemetry for Bridge {
    fn name(&self) -> String {
        format!("ROS 2 (domain {})", self.domain)
    }

    fn tick(&mut self, k: &Tick<'_>) {
        let stamp = self.stamp(k.t);
        let mut transforms = vec![
            stamped(stamp, "plate", "odom", planar(&Pose2::new(0.0, 0.0, 0.0))),
            stamped(stamp, "odom", "base_link", planar(&k.pose)),
        ];
        if let Some(t) = &k.truth {
            transforms.push(stamped(stamp, "plate", "base_link_truth", planar(&t.pose)));
        }
        self.send(|s| s.tf.publish(TFMessage { transforms }).is_ok());
        let twist = convert::twist_between(self.last_pose, k.t, &k.pose);
        self.last_pose = Some((k.t, k.pose));
        let odom = Odometry {
            header: self.header(k.t, "odom"),
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: msg::Pose {
                    position: Vector3 {
                        x: k.pose.x,
                        y: k.pose.y,
                        z: 0.0,
                    },
                    orientation: Quaternion::yaw(k.pose.heading),
                },
                // Planar: z, roll and pitch are known (the plate); the rest is not stated.
                covariance: diagonal([0.0, 0.0, 1e-9, 1e-9, 1e-9, 0.0]),
            },
            twist: TwistWithCovariance {
                twist,
                covariance: diagonal([0.0, 0.0, 1e-9, 1e-9, 1e-9, 0.0]),
            },
        };
        self.send(|s| s.odom.publish(odom).is_ok());
        let d = &mut self.components[DRIVE];
        d.set("cmd_left_mm_s", format!("{:.1}", k.cmd.0 * 1e3));
        d.set("cmd_right_mm_s", format!("{:.1}", k.cmd.1 * 1e3));
        let m = &mut self.components[MISSION];
        m.set("x_mm", format!("{:.1}", k.pose.x * 1e3));
        m.set("y_mm", format!("{:.1}", k.pose.y * 1e3));
        m.set("heading_deg", format!("{:.2}", k.pose.heading.to_degrees()));
        m.set("edge_mm", format!("{:.1}", k.state.0 * 1e3));
        m.set("skew_deg", format!("{:.2}", k.state.1.to_degrees()));
        // The drive's state is asked whenever an observer watches; a tick without it says
        // nothing new of the drive.
        if let Some(drive) = k.drive {
            let level = match drive {
                DriveStatus::Ready | DriveStatus::Stopped => DiagnosticStatus::OK,
                _ => DiagnosticStatus::ERROR,
            };
            self.standing(k.t, DRIVE, level, drive_text(drive));
        }
        if self
            .last_diagnostics
            .is_none_or(|t0| k.t - t0 >= DIAGNOSTICS_PERIOD - 1e-9)
        {
            self.publish_diagnostics(k.t);
        }
    }

    /// Every frame is published.
    fn wants_frame(&mut self) -> bool {
        true
    }

    fn frame(&mut self, t: Real, data: &[u16], k: &Intrinsics) {
        let header = self.header(t, "camera_depth_optical_frame");
        let image = Image {
            header: header.clone(),
            height: k.height,
            width: k.width,
            encoding: "16UC1".into(),
            is_bigendian: 0,
            step: 2 * k.width,
            data: depth_bytes(data),
        };
        self.send(|s| s.image.publish(image).is_ok());
        let info = camera_info(header, k);
        self.send(|s| s.info.publish(info).is_ok());
    }

    fn edge_points(&mut self, t: Real, pts: &[Point3]) {
        let header = self.header(t, "base_link");
        let cloud = convert::cloud(header, pts.iter().map(|p| [p.x, p.y, p.z]));
        self.send(|s| s.points.publish(cloud).is_ok());
    }

    fn encoders(&mut self, _t: Real, e: &EncoderCounts) {
        let d = &mut self.components[DRIVE];
        d.set("encoder_left", e.left.to_string());
        d.set("encoder_right", e.right.to_string());
    }

    fn estimate(&mut self, t: Real, _leg: usize, e: Option<&EdgeEstimate>, refused: Option<&str>) {
        self.counts.frames += 1;
        let frames = self.counts.frames.to_string();
        let c = &mut self.components[LOCALIZER];
        c.set("frames", frames);
        match (e, refused) {
            (Some(e), _) => {
                c.set(
                    "parallel_distance_mm",
                    format!("{:.2}", e.parallel_distance * 1e3),
                );
                c.set("skew_deg", format!("{:.3}", e.skew.to_degrees()));
                c.set(
                    "perpendicular_distance_mm",
                    e.perpendicular_distance
                        .map_or(String::new(), |d| format!("{:.1}", d * 1e3)),
                );
                c.set("edge_points", e.quality.edge_points.to_string());
                self.standing(t, LOCALIZER, DiagnosticStatus::OK, "edge found".into());
            }
            (None, r) => {
                self.counts.refused += 1;
                c.set("refused_frames", self.counts.refused.to_string());
                let why = r.unwrap_or("no estimate");
                self.standing(
                    t,
                    LOCALIZER,
                    DiagnosticStatus::WARN,
                    format!("refused: {why}"),
                );
            }
        }
    }

    fn gauge(&mut self, t: Real, id: &str, at: (Real, Real), thickness: Real) {
        let c = &mut self.components[PROBE];
        c.set("last_gauge", id.into());
        c.set("last_gauge_x_mm", format!("{:.1}", at.0 * 1e3));
        c.set("last_gauge_y_mm", format!("{:.1}", at.1 * 1e3));
        c.set("last_thickness_mm", format!("{:.3}", thickness * 1e3));
        self.counts.gauges += 1;
        c.set("gauges_taken", self.counts.gauges.to_string());
        let message = format!("gauge {id}: {:.2} mm", thickness * 1e3);
        self.standing(t, PROBE, DiagnosticStatus::OK, message);
    }

    fn scan(&mut self, t: Real, line: usize, at: (Real, Real), s: &ScanSample) {
        let c = &mut self.components[PROBE];
        c.set("line", line.to_string());
        c.set("back_wall_percent", format!("{:.1}", s.back_wall * 100.0));
        if s.indication.is_some() {
            self.counts.indications += 1;
        }
        c.set("indication_samples", self.counts.indications.to_string());
        let message = match s.indication {
            Some(i) => format!(
                "indication on line {line} at ({:.0}, {:.0}) mm: depth {:.1} mm, {:.0} %",
                at.0 * 1e3,
                at.1 * 1e3,
                i.depth * 1e3,
                i.amplitude * 100.0
            ),
            None => format!("scanning line {line}"),
        };
        self.standing(t, PROBE, DiagnosticStatus::OK, message);
    }

    fn leg(&mut self, _t: Real, leg: &PlannedLeg, kind: &str) {
        let c = &mut self.components[MISSION];
        c.set("leg", leg.number.to_string());
        c.set("leg_kind", kind.into());
        c.set("travel", leg.travel.to_string());
    }

    fn mission(&mut self, t: Real, s: &MissionState<'_>) {
        let text = s.to_json().to_string();
        self.send(|b| b.state.publish(StringMsg { data: text }).is_ok());
        let c = &mut self.components[MISSION];
        c.set("state", s.phase.as_str().into());
        c.set("legs_done", s.legs_done.to_string());
        c.set("legs_total", s.legs_total.to_string());
        let (level, message) = match (s.phase, s.stop) {
            (Phase::Stopped, Some(stop)) => (
                DiagnosticStatus::ERROR,
                format!("stopped ({}): {}", stop.kind, stop.message),
            ),
            (phase, _) => (DiagnosticStatus::OK, phase.as_str().to_string()),
        };
        // A stop caused by a component shows on that component too.
        if let Some(stop) = s.stop {
            let which = stop.part.map(|p| match p {
                Part::FrameSource | Part::Localizer => LOCALIZER,
                Part::Drive => DRIVE,
                Part::Probe => PROBE,
            });
            if let Some(w) = which {
                let m = stop.message.clone();
                self.standing(t, w, DiagnosticStatus::ERROR, m);
            }
        }
        self.components[MISSION].level = level;
        self.components[MISSION].message = message;
        // Every change of the mission goes out at once.
        self.publish_diagnostics(t);
    }

    fn log(&mut self, t: Real, level: Level, text: &str) {
        let log = Log {
            stamp: self.stamp(t),
            level: match level {
                Level::Info => Log::INFO,
                Level::Warning => Log::WARN,
                Level::Error => Log::ERROR,
            },
            name: "planner".into(),
            msg: text.into(),
            file: String::new(),
            function: String::new(),
            line: 0,
        };
        self.send(|s| s.rosout.publish(log).is_ok());
    }

    fn dropped(&self) -> u64 {
        self.dropped
    }

    fn close(&mut self) -> std::io::Result<()> {
        self.stop_listening();
        // Latched samples stay with the writer: give late subscribers a moment to fetch the
        // final mission state before the participant leaves.
        std::thread::sleep(Duration::from_millis(200));
        Ok(())
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        self.stop_listening();
    }
}
