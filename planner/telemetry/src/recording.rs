//! The run's Foxglove recording, `run.mcap`: written as the run goes (zstd chunks, so a crash
//! loses at most the chunk being filled), stamped with the executor's clock (simulated time in
//! simulation, so identical runs give identical files), in the frames of CONVENTIONS.md as a
//! REP 105 chain: `plate` → `odom` → `base_link` → `camera_depth_optical_frame`, and
//! `base_link_truth` in simulation. Well-known Foxglove schemas where one fits; JSON with a
//! JSON Schema for the engine's own records; the localizer's edge points as a point cloud.

use crate::background::Background;
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{
    CameraCalibration, Color, CubePrimitive, FrameTransform, FrameTransforms, LinePrimitive, Log,
    PackedElementField, Point3 as FPoint3, PointCloud, Pose as FPose, Quaternion, RawImage,
    SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3 as FVector3,
};
use foxglove::{
    Channel, ChannelBuilder, Context, McapWriteOptions, McapWriter, RawChannel, Schema,
};
use planner_exec::telemetry::{
    Level, MissionState, Telemetry, Tick, depth_bytes, drive_text, xyz_f32_bytes,
};
use planner_mission::model::Mission;
use planner_plan::plan::Plan;
use planner_sdk::math::Real;
use planner_sdk::{CameraMount, Intrinsics};
use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

/// How the run the recording is of keeps time, which decides how its writer competes for the
/// machine ([`crate::background`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// A simulation as fast as the machine allows: the writer takes only idle time.
    AsFastAsPossible,
    /// The wall clock's (hardware, watched live): the writer competes as any thread.
    WallClock,
}

impl Pace {
    /// The pace of a run on the wall clock or not.
    pub fn of(on_wall: bool) -> Pace {
        if on_wall {
            Pace::WallClock
        } else {
            Pace::AsFastAsPossible
        }
    }
}

/// Chunk size: small enough that a power cut loses little, large enough to compress well.
const CHUNK_BYTES: u64 = 1 << 20;

fn stamp_ns(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// Log time of run time `t`, ns.
pub(crate) fn nanos(t: Real) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn yaw(h: Real) -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: (h / 2.0).sin(),
        w: (h / 2.0).cos(),
    }
}

/// The optical frame's orientation in `base_link`: the mount's yaw, pitch (positive looks down)
/// and roll, then the optical convention (z along the view, x right, y down).
pub(crate) fn optical_rotation(m: &CameraMount) -> nalgebra::UnitQuaternion<Real> {
    let mount = nalgebra::UnitQuaternion::from_euler_angles(m.roll, m.pitch, m.yaw);
    let to_optical =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.5, -0.5, 0.5, -0.5));
    mount * to_optical
}

fn optical(m: &CameraMount) -> Quaternion {
    let q = optical_rotation(m);
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn transform(
    at: Timestamp,
    parent: &str,
    child: &str,
    p: (Real, Real, Real),
    q: Quaternion,
) -> FrameTransform {
    FrameTransform {
        timestamp: Some(at),
        parent_frame_id: parent.into(),
        child_frame_id: child.into(),
        translation: Some(FVector3 {
            x: p.0,
            y: p.1,
            z: p.2,
        }),
        rotation: Some(q),
    }
}

/// `/edge/estimate`: the localizer's answer for a frame, as recorded and as replay compares it.
/// The `_m`, `_rad` and residual fields carry the same estimate in SI units to the bit, so that
/// a replay of a recording without that frame's image feeds the fusion exactly what it had.
pub(crate) fn estimate_json(
    leg: usize,
    e: Option<&planner_sdk::EdgeEstimate>,
    refused: Option<&str>,
) -> serde_json::Value {
    serde_json::json!({
        "leg": leg,
        "parallel_distance_mm": e.map(|e| e.parallel_distance * 1e3),
        "skew_deg": e.map(|e| e.skew.to_degrees()),
        "perpendicular_distance_mm": e.and_then(|e| e.perpendicular_distance).map(|d| d * 1e3),
        "edge_points": e.map(|e| e.quality.edge_points),
        "refused": refused,
        "edge_side": e.map(|e| e.edge_side.to_string()),
        "parallel_distance_m": e.map(|e| e.parallel_distance),
        "skew_rad": e.map(|e| e.skew),
        "perpendicular_distance_m": e.and_then(|e| e.perpendicular_distance),
        "line_residual_m": e.map(|e| e.quality.line_residual),
        "plane_residual_m": e.map(|e| e.quality.plane_residual),
        "missing_fraction": e.map(|e| e.quality.missing_fraction),
        "parallel_sigma_m": e.map(|e| e.quality.parallel_sigma),
        "skew_sigma_rad": e.map(|e| e.quality.skew_sigma),
    })
}

/// `/cmd/wheels`: the wheel commands of a tick, m/s, recorded in mm/s.
pub(crate) fn command_json(cmd: (Real, Real)) -> serde_json::Value {
    serde_json::json!({"left_mm_s": cmd.0 * 1e3, "right_mm_s": cmd.1 * 1e3})
}

/// A JSON channel with its schema.
fn json_channel(
    ctx: &Arc<Context>,
    topic: &str,
    name: &str,
    schema: serde_json::Value,
) -> Arc<RawChannel> {
    ChannelBuilder::new(topic)
        .context(ctx)
        .message_encoding("json")
        .schema(Schema::new(
            name,
            "jsonschema",
            schema.to_string().into_bytes(),
        ))
        .build_raw()
        .expect("a new topic on a fresh context")
}

fn object(props: &[(&str, &str)]) -> serde_json::Value {
    let mut p = serde_json::Map::new();
    for (k, t) in props {
        let ty: serde_json::Value = if t.ends_with('?') {
            serde_json::json!([t.trim_end_matches('?'), "null"])
        } else {
            serde_json::json!(t)
        };
        p.insert((*k).into(), serde_json::json!({"type": ty}));
    }
    serde_json::json!({"type": "object", "properties": p})
}

/// A recorded 848×480 depth image with its calibration, compressed, bytes (measured: 103.1 MB
/// for 330 frames of the receipt example, less the run without images).
pub const BYTES_PER_IMAGE: f64 = 311_000.0;

/// Everything else a tick records (pose, estimate, command, edge points, diagnostics), bytes
/// (measured: 0.59 MB for the 370 ticks of the same run without images).
pub const BYTES_PER_TICK: f64 = 1_600.0;

/// What the record files (`track.csv`, `scans.csv`, the log and journal) take a tick, bytes, at
/// the most (measured: 1.9 MB for the 14 000 ticks of the receipt example).
pub const RECORD_BYTES_PER_TICK: f64 = 250.0;

/// The size of the recording of a `duration_s` mission at `rate_hz` recording one depth image
/// in `image_every` (0: none), bytes: every tick's records and, at the most, an image a tick.
pub fn estimated_bytes(duration_s: f64, rate_hz: f64, image_every: u32) -> f64 {
    let ticks = duration_s * rate_hz;
    let images = if image_every == 0 {
        0.0
    } else {
        ticks / f64::from(image_every)
    };
    ticks * BYTES_PER_TICK + images * BYTES_PER_IMAGE
}

/// The static transforms and the plan drawn, each with its channel.
type Statics = (
    Arc<Channel<FrameTransforms>>,
    FrameTransforms,
    Arc<Channel<SceneUpdate>>,
    SceneUpdate,
);

/// The open recording.
pub struct Recording {
    ctx: Arc<Context>,
    server: Option<foxglove::WebSocketServerHandle>,
    /// What a viewer joining late still needs: re-sent every second while serving live.
    statics: Option<Statics>,
    last_statics: Real,
    writer: Option<foxglove::McapWriterHandle<File>>,
    /// The thread every message after those written at creation is logged on.
    bg: Background,
    tf: Arc<Channel<FrameTransforms>>,
    image: Arc<Channel<RawImage>>,
    points: Arc<Channel<PointCloud>>,
    info: Arc<Channel<CameraCalibration>>,
    log: Arc<Channel<Log>>,
    json: BTreeMap<&'static str, Arc<RawChannel>>,
    image_every: u32,
    frames: u64,
    /// Whether the frame about to come is one whose image is recorded.
    record_frame: bool,
    /// Unix time of run time 0, ns: what every log time and stamp counts from.
    epoch_ns: u64,
}

impl Recording {
    /// Log time of run time `t`, ns since the Unix epoch.
    fn ns(&self, t: Real) -> u64 {
        self.epoch_ns + nanos(t)
    }

    fn stamp(&self, t: Real) -> Timestamp {
        stamp_ns(self.ns(t))
    }

    /// Creates `path` and writes what is known before the run: metadata (mission text, plan,
    /// software and plugin versions), the static transforms and the plan drawn in 3D.
    /// `epoch_ns` is the Unix time of run time 0, ns: the wall clock's on hardware, the
    /// mission's `simulation.start_utc` for a simulated run (identical runs stay identical).
    pub fn create(
        path: &Path,
        plan: &Plan,
        mission_text: &str,
        plugins: &[(&str, &str)],
        epoch_ns: u64,
        pace: Pace,
    ) -> std::io::Result<Recording> {
        let io = |e: foxglove::FoxgloveError| std::io::Error::other(e.to_string());
        let file = File::create(path)?;
        let ctx = Context::new();
        let options = McapWriteOptions::new()
            .compression(Some(foxglove::McapCompression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .compression_level(1)
            .compression_threads(0)
            .profile("");
        let writer = McapWriter::with_options(options)
            .context(&ctx)
            .create(file)
            .map_err(io)?;
        let m = &plan.mission;
        let mut meta = BTreeMap::new();
        meta.insert(
            "software".to_string(),
            format!("planner {}", env!("CARGO_PKG_VERSION")),
        );
        meta.insert("mission".to_string(), m.name.clone());
        meta.insert("mission_file".to_string(), mission_text.to_string());
        meta.insert("start_unix_ns".to_string(), epoch_ns.to_string());
        meta.insert(
            "plan".to_string(),
            planner_plan::json::to_json(plan).to_string(),
        );
        for (slot, name) in plugins {
            meta.insert(format!("plugin.{slot}"), name.to_string());
        }
        writer.write_metadata("planner", meta).map_err(io)?;
        let tf_static: Channel<FrameTransforms> = ctx.channel_builder("/tf_static").build();
        let tf = ctx.channel_builder("/tf").build();
        let image = ctx.channel_builder("/camera/depth/image_rect_raw").build();
        let points = ctx.channel_builder("/edge/points").build();
        let info = ctx.channel_builder("/camera/depth/camera_info").build();
        let scene: Channel<SceneUpdate> = ctx.channel_builder("/plan").build();
        let log = ctx.channel_builder("/rosout").build();
        let mut json = BTreeMap::new();
        for (topic, name, props) in [
            (
                "/edge/estimate",
                "planner.EdgeEstimate",
                &[
                    ("leg", "integer"),
                    ("parallel_distance_mm", "number?"),
                    ("skew_deg", "number?"),
                    ("perpendicular_distance_mm", "number?"),
                    ("edge_points", "integer?"),
                    ("refused", "string?"),
                    ("edge_side", "string?"),
                    ("parallel_distance_m", "number?"),
                    ("skew_rad", "number?"),
                    ("perpendicular_distance_m", "number?"),
                    ("line_residual_m", "number?"),
                    ("plane_residual_m", "number?"),
                    ("missing_fraction", "number?"),
                    ("parallel_sigma_m", "number?"),
                    ("skew_sigma_rad", "number?"),
                ][..],
            ),
            (
                "/fusion/state",
                "planner.FusionState",
                &[
                    ("leg", "integer"),
                    ("x_mm", "number"),
                    ("y_mm", "number"),
                    ("heading_deg", "number"),
                    ("edge_mm", "number"),
                    ("skew_deg", "number"),
                    ("ahead_mm", "number"),
                ][..],
            ),
            (
                "/cmd/wheels",
                "planner.WheelCommand",
                &[("left_mm_s", "number"), ("right_mm_s", "number")][..],
            ),
            (
                "/drive/status",
                "planner.DriveStatus",
                &[("status", "string")][..],
            ),
            (
                "/probe/gauge",
                "planner.Gauge",
                &[
                    ("id", "string"),
                    ("x_mm", "number"),
                    ("y_mm", "number"),
                    ("thickness_mm", "number"),
                    ("thickness_m", "number"),
                ][..],
            ),
            (
                "/probe/scan",
                "planner.ScanSample",
                &[
                    ("line", "integer"),
                    ("x_mm", "number"),
                    ("y_mm", "number"),
                    ("back_wall_percent", "number"),
                    ("indication_depth_mm", "number?"),
                    ("indication_amplitude_percent", "number?"),
                    ("thickness_mm", "number?"),
                    ("coupling_lost", "boolean"),
                    ("sample", "object"),
                ][..],
            ),
            (
                "/drive/encoders",
                "planner.EncoderCounts",
                &[("left", "integer"), ("right", "integer")][..],
            ),
            (
                "/camera/depth/units",
                "planner.DepthUnits",
                &[("depth_scale", "number")][..],
            ),
            (
                "/mission/state",
                "planner.MissionState",
                &[
                    ("state", "string"),
                    ("mission", "string"),
                    ("leg", "integer?"),
                    ("legs_done", "integer"),
                    ("legs_total", "integer"),
                    ("stop_kind", "string?"),
                    ("stop_message", "string?"),
                ][..],
            ),
            (
                "/mission/leg",
                "planner.Leg",
                &[
                    ("leg", "integer"),
                    ("kind", "string"),
                    ("travel", "string"),
                    ("edge_side", "string?"),
                    ("from_mm", "array"),
                    ("to_mm", "array"),
                ][..],
            ),
        ] {
            json.insert(topic, json_channel(&ctx, topic, name, object(props)));
        }
        // Static: the camera on the crawler.
        let mount = &m.crawler.camera.mount;
        let p = mount.position;
        let camera = FrameTransforms {
            transforms: vec![transform(
                stamp_ns(epoch_ns),
                "base_link",
                "camera_depth_optical_frame",
                (p.x, p.y, p.z),
                optical(mount),
            )],
        };
        tf_static.log_with_time(&camera, epoch_ns);
        let drawn = plan_scene(plan, stamp_ns(epoch_ns));
        scene.log_with_time(&drawn, epoch_ns);
        Ok(Recording {
            ctx,
            server: None,
            statics: Some((Arc::new(tf_static), camera, Arc::new(scene), drawn)),
            last_statics: 0.0,
            writer: Some(writer),
            bg: Background::start(pace == Pace::AsFastAsPossible)?,
            tf: Arc::new(tf),
            image: Arc::new(image),
            points: Arc::new(points),
            info: Arc::new(info),
            log: Arc::new(log),
            json,
            image_every: m.recording.depth_image_every,
            frames: 0,
            record_frame: false,
            epoch_ns,
        })
    }

    /// Serves the same channels live on the Foxglove WebSocket protocol at `host:port` (the
    /// SDK's server); returns the port bound.
    pub fn serve(&mut self, host: &str, port: u16) -> std::io::Result<u16> {
        let server = foxglove::WebSocketServer::new()
            .name("planner")
            .bind(host, port)
            .context(&self.ctx)
            .start_blocking()
            .map_err(|e| std::io::Error::other(format!("live view on {host}:{port}: {e}")))?;
        let bound = server.port();
        self.server = Some(server);
        Ok(bound)
    }

    fn json(&mut self, topic: &str, t: Real, v: serde_json::Value) {
        if let Some(c) = self.json.get(topic).cloned() {
            let log_time = Some(self.ns(t));
            self.bg.run(move || {
                c.log_with_meta(
                    v.to_string().as_bytes(),
                    foxglove::PartialMetadata { log_time },
                )
            });
        }
    }

    /// Logs `msg` on `channel` at `ns`, on the logging thread.
    fn send<T: foxglove::Encode + Send + Sync + 'static>(
        &mut self,
        channel: Arc<Channel<T>>,
        msg: T,
        ns: u64,
    ) {
        self.bg.run(move || channel.log_with_time(&msg, ns));
    }
}

impl Telemetry for Recording {
    fn name(&self) -> String {
        planner_records::RunFile::Recording.name().into()
    }

    /// One control tick: transforms, fused state, wheel commands, drive state.
    fn tick(&mut self, k: &Tick<'_>) {
        if self.server.is_some()
            && k.t - self.last_statics >= 1.0
            && let Some((tf_static, camera, scene, drawn)) = self.statics.clone()
        {
            self.last_statics = k.t;
            let ns = self.ns(k.t);
            self.send(tf_static, camera, ns);
            self.send(scene, drawn, ns);
        }
        let at = self.stamp(k.t);
        let mut transforms = vec![
            transform(at, "plate", "odom", (0.0, 0.0, 0.0), yaw(0.0)),
            transform(
                at,
                "odom",
                "base_link",
                (k.pose.x, k.pose.y, 0.0),
                yaw(k.pose.heading),
            ),
        ];
        if let Some(tp) = k.truth.map(|t| t.pose) {
            transforms.push(transform(
                at,
                "plate",
                "base_link_truth",
                (tp.x, tp.y, 0.0),
                yaw(tp.heading),
            ));
        }
        self.send(
            self.tf.clone(),
            FrameTransforms { transforms },
            self.ns(k.t),
        );
        self.json(
            "/fusion/state",
            k.t,
            serde_json::json!({
                "leg": k.leg,
                "x_mm": k.pose.x * 1e3, "y_mm": k.pose.y * 1e3,
                "heading_deg": k.pose.heading.to_degrees(),
                "edge_mm": k.state.0 * 1e3, "skew_deg": k.state.1.to_degrees(), "ahead_mm": k.state.2 * 1e3,
            }),
        );
        self.json("/cmd/wheels", k.t, command_json(k.cmd));
        if let Some(drive) = k.drive {
            self.json(
                "/drive/status",
                k.t,
                serde_json::json!({"status": drive_text(drive)}),
            );
        }
        // The tick is the last call of a control tick: its messages go over together.
        self.bg.flush();
    }

    /// Every `depth_image_every`th frame the localizer uses.
    fn wants_frame(&mut self) -> bool {
        self.frames += 1;
        self.record_frame =
            self.image_every != 0 && (self.frames - 1).is_multiple_of(self.image_every as u64);
        self.record_frame
    }

    /// A depth frame the localizer used (every `depth_image_every`th) with its calibration.
    fn frame(&mut self, t: Real, data: &[u16], k: &Intrinsics) {
        if !std::mem::take(&mut self.record_frame) {
            return;
        }
        // The message owns its pixels, so each image needs its own buffer.
        let pixels = depth_bytes(data);
        let frame_id = "camera_depth_optical_frame".to_string();
        let ns = self.ns(t);
        self.send(
            self.image.clone(),
            RawImage {
                timestamp: Some(self.stamp(t)),
                frame_id: frame_id.clone(),
                width: k.width,
                height: k.height,
                encoding: "16UC1".into(),
                step: 2 * k.width,
                data: pixels.into(),
            },
            ns,
        );
        self.send(
            self.info.clone(),
            CameraCalibration {
                timestamp: Some(self.stamp(t)),
                frame_id,
                width: k.width,
                height: k.height,
                distortion_model: "plumb_bob".into(),
                d: vec![0.0; 5],
                k: vec![k.fx, 0.0, k.ppx, 0.0, k.fy, k.ppy, 0.0, 0.0, 1.0],
                r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                p: vec![
                    k.fx, 0.0, k.ppx, 0.0, 0.0, k.fy, k.ppy, 0.0, 0.0, 0.0, 1.0, 0.0,
                ],
            },
            ns,
        );
        self.json(
            "/camera/depth/units",
            t,
            serde_json::json!({"depth_scale": k.depth_scale}),
        );
    }

    /// The edge points the localizer's fit used (crawler frame, plate surface).
    fn edge_points(&mut self, t: Real, pts: &[planner_sdk::math::Point3]) {
        let data = xyz_f32_bytes(pts.iter().map(|p| [p.x, p.y, p.z]));
        let field = |name: &str, offset| PackedElementField {
            name: name.into(),
            offset,
            r#type: NumericType::Float32 as i32,
        };
        let ns = self.ns(t);
        self.send(
            self.points.clone(),
            PointCloud {
                timestamp: Some(self.stamp(t)),
                frame_id: "base_link".into(),
                pose: identity_at(0.0, 0.0, 0.0),
                point_stride: 12,
                fields: vec![field("x", 0), field("y", 4), field("z", 8)],
                data: data.into(),
            },
            ns,
        );
    }

    /// The encoder counts read at a tick (what replay feeds back as the drive).
    fn encoders(&mut self, t: Real, e: &planner_sdk::EncoderCounts) {
        self.json(
            "/drive/encoders",
            t,
            serde_json::json!({"left": e.left, "right": e.right}),
        );
    }

    /// The localizer's answer for a frame.
    fn estimate(
        &mut self,
        t: Real,
        leg: usize,
        e: Option<&planner_sdk::EdgeEstimate>,
        refused: Option<&str>,
    ) {
        self.json("/edge/estimate", t, estimate_json(leg, e, refused));
    }

    /// A spot thickness reading.
    fn gauge(&mut self, t: Real, id: &str, at: (Real, Real), thickness: Real) {
        self.json(
            "/probe/gauge",
            t,
            // The reading in SI too, exactly, for replay.
            serde_json::json!({"id": id, "x_mm": at.0 * 1e3, "y_mm": at.1 * 1e3, "thickness_mm": thickness * 1e3, "thickness_m": thickness}),
        );
    }

    /// A line-scan sample.
    fn scan(&mut self, t: Real, line: usize, at: (Real, Real), s: &planner_sdk::ScanSample) {
        self.json(
            "/probe/scan",
            t,
            serde_json::json!({
                "line": line, "x_mm": at.0 * 1e3, "y_mm": at.1 * 1e3,
                "back_wall_percent": s.back_wall * 100.0,
                "indication_depth_mm": s.indication.map(|i| i.depth * 1e3),
                "indication_amplitude_percent": s.indication.map(|i| i.amplitude * 100.0),
                "thickness_mm": s.thickness.map(|t| t * 1e3),
                "coupling_lost": s.coupling_lost,
                "sample": {
                    "back_wall": s.back_wall,
                    "indication": s.indication.map(|i| serde_json::json!({"depth": i.depth, "amplitude": i.amplitude})),
                    "thickness": s.thickness,
                    "coupling_lost": s.coupling_lost,
                },
            }),
        );
    }

    /// A leg starting.
    fn leg(&mut self, t: Real, leg: &planner_plan::plan::PlannedLeg, kind: &str) {
        self.json(
            "/mission/leg",
            t,
            serde_json::json!({
                "leg": leg.number, "kind": kind, "travel": leg.travel.to_string(),
                "from_mm": [leg.from.x * 1e3, leg.from.y * 1e3], "to_mm": [leg.to.x * 1e3, leg.to.y * 1e3],
                // What a frame of the leg is to be localized against, read back by
                // `planner localize --mcap`.
                "edge_side": match leg.guidance {
                    planner_sdk::Guidance::ParallelEdge { side, .. } => Some(side.to_string()),
                    planner_sdk::Guidance::Odometry { .. } => None,
                },
            }),
        );
    }

    fn mission(&mut self, t: Real, s: &MissionState<'_>) {
        self.json("/mission/state", t, s.to_json());
    }

    /// A log line (`/rosout`).
    fn log(&mut self, t: Real, level: Level, text: &str) {
        let ns = self.ns(t);
        self.send(
            self.log.clone(),
            Log {
                timestamp: Some(self.stamp(t)),
                level: level as i32,
                message: text.into(),
                name: "planner".into(),
                file: String::new(),
                line: 0,
            },
            ns,
        );
    }

    fn close(&mut self) -> std::io::Result<()> {
        // Everything handed over is logged before the file is closed.
        let logged = self.bg.finish();
        if let Some(s) = self.server.take() {
            drop(s.stop());
        }
        let closed = match self.writer.take() {
            Some(w) => w
                .close()
                .map(|_| ())
                .map_err(|e| std::io::Error::other(e.to_string())),
            None => Ok(()),
        };
        closed.and(logged)
    }
}

impl Drop for Recording {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

fn colour(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn point(x: Real, y: Real, z: Real) -> FPoint3 {
    FPoint3 { x, y, z }
}

fn identity_at(x: Real, y: Real, z: Real) -> Option<FPose> {
    Some(FPose {
        position: Some(FVector3 { x, y, z }),
        orientation: Some(yaw(0.0)),
    })
}

/// The plan in 3D, in the plate frame: the plate, its scan lines, the gauges and the legs.
fn plan_scene(plan: &Plan, at: Timestamp) -> SceneUpdate {
    let m: &Mission = &plan.mission;
    let (l, w, th) = (m.plate.length, m.plate.width, m.plate.thickness);
    let plate = CubePrimitive {
        pose: identity_at(l / 2.0, w / 2.0, -th / 2.0),
        size: Some(FVector3 { x: l, y: w, z: th }),
        color: colour(0.55, 0.57, 0.6, 0.8),
    };
    let line_points: Vec<FPoint3> = plan
        .layout
        .lines
        .iter()
        .flat_map(|s| match s.axis {
            planner_plan::pattern::Axis::X => [
                point(s.from, s.position, 0.001),
                point(s.to, s.position, 0.001),
            ],
            planner_plan::pattern::Axis::Y => [
                point(s.position, s.from, 0.001),
                point(s.position, s.to, 0.001),
            ],
        })
        .collect();
    let lines = LinePrimitive {
        r#type: 2, // line list
        pose: identity_at(0.0, 0.0, 0.0),
        thickness: 0.01,
        scale_invariant: false,
        points: line_points,
        color: colour(0.1, 0.5, 0.9, 1.0),
        colors: Vec::new(),
        indices: Vec::new(),
    };
    let legs = LinePrimitive {
        r#type: 0, // strip
        pose: identity_at(0.0, 0.0, 0.0),
        thickness: 0.004,
        scale_invariant: false,
        points: std::iter::once(
            plan.legs
                .first()
                .map_or(point(0.0, 0.0, 0.002), |g| point(g.from.x, g.from.y, 0.002)),
        )
        .chain(plan.legs.iter().map(|g| point(g.to.x, g.to.y, 0.002)))
        .collect(),
        color: colour(0.9, 0.6, 0.1, 1.0),
        colors: Vec::new(),
        indices: Vec::new(),
    };
    let gauges: Vec<SpherePrimitive> = plan
        .layout
        .gauges
        .iter()
        .map(|g| SpherePrimitive {
            pose: identity_at(g.x, g.y, 0.005),
            size: Some(FVector3 {
                x: 0.03,
                y: 0.03,
                z: 0.01,
            }),
            color: colour(0.1, 0.7, 0.3, 1.0),
        })
        .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(at),
            frame_id: "plate".into(),
            id: "plan".into(),
            lifetime: None,
            frame_locked: true,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: vec![plate],
            spheres: gauges,
            cylinders: Vec::new(),
            lines: vec![lines, legs],
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }],
    }
}
