//! The RealSense frame source on librealsense2 (through realsense-rust): a live D435/D435i chosen
//! by serial number or the first found, or a `.bag` playback; optional recording; the
//! post-processing blocks; intrinsics and depth scale from the device, never from the mission.

use crate::config::{HoleFilling, RealsenseConfig};
use planner_sdk::{FrameSource, Intrinsics, PluginError};
use realsense_rust::config::Config;
use realsense_rust::context::Context;
use realsense_rust::frame::{DepthFrame, FrameEx};
use realsense_rust::kind::{Rs2CameraInfo, Rs2Extension, Rs2Format, Rs2Option, Rs2StreamKind};
use realsense_rust::pipeline::{ActivePipeline, FrameWaitError, InactivePipeline};
use realsense_rust::processing_blocks::decimation::Decimation;
use realsense_rust::processing_blocks::hole_filling::HoleFillingFilter;
use realsense_rust::processing_blocks::options::{
    DecimationOptions, HoleFillingOptions, SpatialFilterOptions, TemporalFilterOptions,
};
use realsense_rust::processing_blocks::spatial_filter::SpatialFilter;
use realsense_rust::processing_blocks::temporal_filter::TemporalFilter;
use std::collections::HashSet;
use std::ffi::CString;
use std::path::Path;
use std::time::Duration;

/// How long a playback may pause before it counts as ended: the SDK holds the last frame about
/// 1.5 s before giving up.
const PLAYBACK_END: Duration = Duration::from_millis(2500);

/// Time allowed for each post-processing block.
const BLOCK_TIMEOUT: Duration = Duration::from_millis(500);

struct Blocks {
    decimation: Option<Decimation>,
    spatial: Option<SpatialFilter>,
    temporal: Option<TemporalFilter>,
    holes: Option<HoleFillingFilter>,
}

/// The source.
pub struct RealsenseSource {
    cfg: RealsenseConfig,
    ctx: Context,
    pipeline: Option<ActivePipeline>,
    blocks: Blocks,
    intrinsics: Intrinsics,
    buffer: Vec<u16>,
    /// A frame read at start (to learn the processed intrinsics), handed out first.
    held: bool,
    last_number: Option<u64>,
    ended: bool,
    /// The frame number of the frame in `buffer`.
    pub frame_number: u64,
    /// The device's name and serial, for messages and run records.
    pub device: String,
}

fn init(e: impl std::fmt::Display) -> PluginError {
    PluginError::Init(format!("RealSense: {e}"))
}

impl RealsenseSource {
    /// A source for `cfg` (checked here); nothing is opened until [`FrameSource::start`].
    pub fn new(cfg: RealsenseConfig) -> Result<RealsenseSource, PluginError> {
        cfg.check().map_err(PluginError::Config)?;
        let ctx = Context::new().map_err(init)?;
        let p = &cfg.post_processing;
        let block = |what: &str, e: &dyn std::fmt::Display| init(format!("{what} block: {e}"));
        let mut blocks = Blocks {
            decimation: None,
            spatial: None,
            temporal: None,
            holes: None,
        };
        if let Some(m) = p.decimation {
            let mut b = Decimation::new(1).map_err(|e| block("decimation", &e))?;
            b.apply_options(&DecimationOptions {
                filter_magnitude: Some(m as f32),
            })
            .map_err(|e| block("decimation", &e))?;
            blocks.decimation = Some(b);
        }
        if let Some(s) = &p.spatial {
            let mut b = SpatialFilter::new(1).map_err(|e| block("spatial", &e))?;
            b.apply_options(&SpatialFilterOptions {
                smooth_alpha: s.alpha,
                smooth_delta: s.delta,
                magnitude: s.magnitude,
                holes_fill: s.holes_fill,
            })
            .map_err(|e| block("spatial", &e))?;
            blocks.spatial = Some(b);
        }
        if let Some(t) = &p.temporal {
            let mut b = TemporalFilter::new(1).map_err(|e| block("temporal", &e))?;
            b.apply_options(&TemporalFilterOptions {
                smooth_alpha: t.alpha,
                smooth_delta: t.delta,
                persistence_control: t.persistence,
            })
            .map_err(|e| block("temporal", &e))?;
            blocks.temporal = Some(b);
        }
        if let Some(h) = p.hole_filling {
            let mut b = HoleFillingFilter::new(1).map_err(|e| block("hole filling", &e))?;
            let mode = match h {
                HoleFilling::FillFromLeft => 0.0,
                HoleFilling::FarthestFromAround => 1.0,
                HoleFilling::NearestFromAround => 2.0,
            };
            b.apply_options(&HoleFillingOptions {
                holes_fill: Some(mode),
            })
            .map_err(|e| block("hole filling", &e))?;
            blocks.holes = Some(b);
        }
        let intrinsics = Intrinsics {
            width: cfg.width,
            height: cfg.height,
            ..Intrinsics::D435_848X480
        };
        Ok(RealsenseSource {
            cfg,
            ctx,
            pipeline: None,
            blocks,
            intrinsics,
            buffer: Vec::new(),
            held: false,
            last_number: None,
            ended: false,
            frame_number: 0,
            device: String::new(),
        })
    }

    /// True once a playback has run out of frames.
    pub fn ended(&self) -> bool {
        self.ended
    }

    fn config(&self) -> Result<Config, PluginError> {
        let mut c = Config::new();
        let cfg = &self.cfg;
        if let Some(f) = &cfg.file {
            c.enable_device_from_file(f, false)
                .map_err(|e| init(format!("{}: {e}", f.display())))?;
            // Whatever resolution and rate the recording has.
            c.enable_stream(Rs2StreamKind::Depth, None, 0, 0, Rs2Format::Any, 0)
                .map_err(init)?;
            return Ok(c);
        }
        let devices = self.ctx.query_devices(HashSet::new());
        let serials: Vec<String> = devices
            .iter()
            .filter_map(|d| d.info(Rs2CameraInfo::SerialNumber))
            .map(|s| s.to_string_lossy().into_owned())
            .collect();
        match &cfg.serial {
            None if devices.is_empty() => {
                return Err(init(
                    "no camera found (is it on a USB 3 port? are Intel's udev rules installed?)",
                ));
            }
            Some(s) if !serials.contains(s) => {
                return Err(init(format!(
                    "no camera with serial {s} (found: {})",
                    if serials.is_empty() {
                        "none".to_string()
                    } else {
                        serials.join(", ")
                    }
                )));
            }
            Some(s) => {
                let s = CString::new(s.as_str()).map_err(init)?;
                c.enable_device_from_serial(&s).map_err(init)?;
            }
            None => {}
        }
        c.enable_stream(
            Rs2StreamKind::Depth,
            None,
            cfg.width as usize,
            cfg.height as usize,
            Rs2Format::Z16,
            cfg.fps as usize,
        )
        .map_err(init)?;
        if let Some(r) = &cfg.record {
            c.enable_record_to_file(r)
                .map_err(|e| init(format!("cannot record to {}: {e}", r.display())))?;
        }
        Ok(c)
    }

    /// Runs the frame through the post-processing blocks.
    fn process(&mut self, mut f: DepthFrame) -> Result<DepthFrame, PluginError> {
        let fault = |what: &str, e: &dyn std::fmt::Display| {
            PluginError::Runtime(format!("RealSense {what} block: {e}"))
        };
        if let Some(b) = &mut self.blocks.decimation {
            b.queue(f).map_err(|e| fault("decimation", &e))?;
            f = b.wait(BLOCK_TIMEOUT).map_err(|e| fault("decimation", &e))?;
        }
        if let Some(b) = &mut self.blocks.spatial {
            b.queue(f).map_err(|e| fault("spatial", &e))?;
            f = b.wait(BLOCK_TIMEOUT).map_err(|e| fault("spatial", &e))?;
        }
        if let Some(b) = &mut self.blocks.temporal {
            b.queue(f).map_err(|e| fault("temporal", &e))?;
            f = b.wait(BLOCK_TIMEOUT).map_err(|e| fault("temporal", &e))?;
        }
        if let Some(b) = &mut self.blocks.holes {
            b.queue(f).map_err(|e| fault("hole filling", &e))?;
            f = b
                .wait(BLOCK_TIMEOUT)
                .map_err(|e| fault("hole filling", &e))?;
        }
        Ok(f)
    }

    /// Waits for the next depth frame into the buffer; `Ok(false)` at the end of a playback.
    fn next(&mut self) -> Result<bool, PluginError> {
        let timeout = if self.cfg.file.is_some() {
            PLAYBACK_END
        } else {
            Duration::from_millis(self.cfg.frame_timeout_ms as u64)
        };
        let Some(p) = self.pipeline.as_mut() else {
            return Err(PluginError::Runtime("RealSense: not started".into()));
        };
        let frames = match p.wait(Some(timeout)) {
            Ok(f) => f,
            Err(FrameWaitError::DidTimeoutBeforeFrameArrival) if self.cfg.file.is_some() => {
                self.ended = true;
                return Ok(false);
            }
            Err(FrameWaitError::DidTimeoutBeforeFrameArrival) => {
                return Err(PluginError::Runtime(format!(
                    "RealSense {}: no depth frame for {} ms (camera unplugged or stalled?)",
                    self.device, self.cfg.frame_timeout_ms
                )));
            }
            Err(e) => {
                return Err(PluginError::Runtime(format!(
                    "RealSense {}: {e}",
                    self.device
                )));
            }
        };
        let Some(depth) = frames.frames_of_type::<DepthFrame>().into_iter().next() else {
            return Err(PluginError::Runtime(format!(
                "RealSense {}: a frame set without a depth frame",
                self.device
            )));
        };
        let number = depth.frame_number();
        // A playback that starts over has ended.
        if self.cfg.file.is_some() && self.last_number.is_some_and(|n| number <= n) {
            self.ended = true;
            return Ok(false);
        }
        self.last_number = Some(number);
        let format = depth.stream_profile().format();
        if format != Rs2Format::Z16 {
            return Err(PluginError::Runtime(format!(
                "RealSense {}: the depth stream is {format:?}, the localizer needs Z16",
                self.device
            )));
        }
        let units = depth.depth_units().map_err(|e| {
            PluginError::Runtime(format!("RealSense {}: depth units: {e}", self.device))
        })?;
        let f = self.process(depth)?;
        let k = f.stream_profile().intrinsics().map_err(|e| {
            PluginError::Runtime(format!("RealSense {}: intrinsics: {e}", self.device))
        })?;
        let (w, h, stride) = (f.width(), f.height(), f.stride());
        if f.bits_per_pixel() != 16 || stride < 2 * w || f.get_data_size() < stride * h {
            return Err(PluginError::Runtime(format!(
                "RealSense {}: a {w}×{h} frame of {} bits per pixel, stride {stride}: not Z16",
                self.device,
                f.bits_per_pixel()
            )));
        }
        self.intrinsics = Intrinsics {
            width: w as u32,
            height: h as u32,
            fx: k.fx() as f64,
            fy: k.fy() as f64,
            ppx: k.ppx() as f64,
            ppy: k.ppy() as f64,
            depth_scale: units as f64,
        };
        self.buffer.resize(w * h, 0);
        // SAFETY: the frame holds `get_data_size()` bytes, checked above to cover h rows of
        // `stride` bytes; Z16 pixels are little-endian u16, read bytewise (no alignment assumed).
        let bytes = unsafe {
            std::slice::from_raw_parts(
                f.get_data() as *const std::os::raw::c_void as *const u8,
                stride * h,
            )
        };
        for (row, out) in self.buffer.chunks_exact_mut(w).enumerate() {
            let line = &bytes[row * stride..row * stride + 2 * w];
            for (o, px) in out.iter_mut().zip(line.chunks_exact(2)) {
                *o = u16::from_le_bytes([px[0], px[1]]);
            }
        }
        self.frame_number = number;
        Ok(true)
    }
}

impl FrameSource for RealsenseSource {
    fn name(&self) -> &str {
        crate::NAME
    }

    fn start(&mut self) -> Result<(), PluginError> {
        let config = self.config()?;
        let pipeline = InactivePipeline::try_from(&self.ctx).map_err(init)?;
        let active = pipeline.start(Some(config)).map_err(|e| {
            init(match &self.cfg.file {
                Some(f) => format!(
                    "{}: cannot play it back ({e}): does it hold a depth stream?",
                    f.display()
                ),
                None => format!(
                    "cannot start the depth stream at {}×{} {} Hz: {e}",
                    self.cfg.width, self.cfg.height, self.cfg.fps
                ),
            })
        })?;
        let dev = active.profile().device();
        let info = |i| {
            dev.info(i)
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "?".into())
        };
        self.device = format!(
            "{} #{}",
            info(Rs2CameraInfo::Name),
            info(Rs2CameraInfo::SerialNumber)
        );
        if let (Some(u), None) = (self.cfg.depth_units, &self.cfg.file) {
            let mut done = false;
            for mut s in dev.sensors() {
                if s.extension() == Rs2Extension::DepthSensor {
                    s.set_option(Rs2Option::DepthUnits, u as f32)
                        .map_err(|e| init(format!("depth units {u}: {e}")))?;
                    done = true;
                }
            }
            if !done {
                return Err(init(format!("{} has no depth sensor", self.device)));
            }
        }
        self.pipeline = Some(active);
        // The first frame tells the intrinsics after post-processing.
        if !self.next()? {
            return Err(init(match &self.cfg.file {
                Some(f) => format!("{}: the recording holds no depth frame", f.display()),
                None => "no depth frame".into(),
            }));
        }
        self.held = true;
        Ok(())
    }

    fn stop(&mut self) -> Result<(), PluginError> {
        // Stopping the pipeline closes a recording properly.
        if let Some(p) = self.pipeline.take() {
            drop(p.stop());
        }
        Ok(())
    }

    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }

    fn frame(&mut self, _time_s: f64) -> Result<Option<&[u16]>, PluginError> {
        // Mid-run, the end of a recording is the camera gone: a stop with its reason.
        if !self.advance()? {
            return Err(PluginError::Runtime(format!(
                "the recording {} ended after frame {}",
                self.cfg.file.as_deref().unwrap_or(Path::new("?")).display(),
                self.frame_number
            )));
        }
        Ok(Some(&self.buffer))
    }
}

impl RealsenseSource {
    /// The next frame into the buffer: the one held from start first. `Ok(false)` at the end
    /// of a playback.
    fn advance(&mut self) -> Result<bool, PluginError> {
        if std::mem::take(&mut self.held) {
            return Ok(true);
        }
        Ok(!self.ended && self.next()?)
    }
}

impl crate::Recording for RealsenseSource {
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }

    fn next_frame(&mut self) -> Result<Option<(Intrinsics, &[u16])>, PluginError> {
        Ok(if self.advance()? {
            Some((self.intrinsics, &self.buffer))
        } else {
            None
        })
    }

    fn frame_number(&self) -> u64 {
        self.frame_number
    }
}
