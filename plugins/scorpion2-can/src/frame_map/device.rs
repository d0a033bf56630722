//! A simulated frame-map crawler: follows the command frame only while enabled and while the
//! rolling counter moves, stops and latches a fault on a command or heartbeat timeout, sends
//! its feedback frames at their periods, and can be told to fail or go quiet.

use super::FrameMapConfig;
use crate::frame::Frame;
use crate::memory::Device;
use crate::units::Side;
use std::any::Any;
use std::time::Duration;

/// Fault codes the simulated crawler reports.
pub mod codes {
    /// No command frame within the command timeout.
    pub const COMMAND_TIMEOUT: i64 = 1;
    /// The host's heartbeat stopped.
    pub const HEARTBEAT_LOST: i64 = 2;
    /// The command counter stopped moving.
    pub const STALE_COUNTER: i64 = 3;
}

/// The simulated crawler.
pub struct FrameMapCrawler {
    cfg: FrameMapConfig,
    counts_per_rev: f64,
    acceleration: f64,
    target: (f64, f64),
    speed: (f64, f64),
    turns: (f64, f64),
    enabled: bool,
    fault: Option<i64>,
    last_counter: Option<i64>,
    stale: u32,
    last_command: Option<Duration>,
    last_heartbeat: Option<Duration>,
    last_sent: Vec<Duration>,
    last_tick: Duration,
    quiet: bool,
}

impl FrameMapCrawler {
    /// A crawler speaking `cfg`, with `counts_per_rev` encoders, accelerating at `acceleration`
    /// m/s².
    pub fn new(cfg: FrameMapConfig, counts_per_rev: f64, acceleration: f64) -> FrameMapCrawler {
        let n = cfg.feedback.len();
        FrameMapCrawler {
            counts_per_rev: cfg.counts_per_rev.unwrap_or(counts_per_rev),
            cfg,
            acceleration,
            target: (0.0, 0.0),
            speed: (0.0, 0.0),
            turns: (0.0, 0.0),
            enabled: false,
            fault: None,
            last_counter: None,
            stale: 0,
            last_command: None,
            last_heartbeat: None,
            last_sent: vec![Duration::ZERO; n],
            last_tick: Duration::ZERO,
            quiet: false,
        }
    }

    /// Latches a fault with `code`.
    pub fn fail(&mut self, code: i64) {
        // The first cause stays: what follows a fault is usually its consequence.
        self.fault.get_or_insert(code);
        self.enabled = false;
    }

    /// Stops sending and listening.
    pub fn go_quiet(&mut self) {
        self.quiet = true;
    }

    /// The latched fault.
    pub fn fault(&self) -> Option<i64> {
        self.fault
    }

    /// Wheel speeds now, m/s.
    pub fn speeds(&self) -> (f64, f64) {
        self.speed
    }
}

impl Device for FrameMapCrawler {
    fn receive(&mut self, now: Duration, frame: &Frame, _out: &mut Vec<Frame>) {
        if self.quiet {
            return;
        }
        if let Some(h) = &self.cfg.heartbeat
            && frame.id == h.id
            && frame.extended == h.extended
        {
            self.last_heartbeat = Some(now);
            return;
        }
        let c = &self.cfg.command;
        if frame.id != c.id || frame.extended != c.extended {
            return;
        }
        let d = frame.data();
        if let Some(f) = c.fault_reset
            && f.get(d)
        {
            self.fault = None;
            self.stale = 0;
        }
        if let Some(f) = c.counter {
            let v = f.raw(d);
            if self.last_counter == Some(v) {
                self.stale += 1;
                if self.stale >= 3 {
                    self.fail(codes::STALE_COUNTER);
                }
                return;
            }
            self.stale = 0;
            self.last_counter = Some(v);
        }
        self.last_command = Some(now);
        if c.estop.is_some_and(|f| f.get(d)) {
            self.enabled = false;
            self.speed = (0.0, 0.0);
            self.target = (0.0, 0.0);
            return;
        }
        self.enabled = self.fault.is_none() && c.enable.is_none_or(|f| f.get(d));
        self.target = if self.enabled {
            (
                c.left_speed.value(d) / 1000.0,
                c.right_speed.value(d) / 1000.0,
            )
        } else {
            (0.0, 0.0)
        };
    }

    fn tick(&mut self, now: Duration, out: &mut Vec<Frame>) {
        let dt = (now - self.last_tick).as_secs_f64();
        self.last_tick = now;
        let timeout = Duration::from_millis(self.cfg.command_timeout_ms as u64);
        if self.enabled
            && let Some(t) = self.last_command
            && now - t > timeout
        {
            self.fail(codes::COMMAND_TIMEOUT);
        }
        if let (Some(h), Some(t)) = (&self.cfg.heartbeat, self.last_heartbeat)
            && now - t > Duration::from_millis(3 * h.period_ms as u64)
        {
            self.last_heartbeat = None;
            self.fail(codes::HEARTBEAT_LOST);
        }
        if !self.enabled {
            self.target = (0.0, 0.0);
        }
        let step = self.acceleration * dt;
        self.speed.0 += (self.target.0 - self.speed.0).clamp(-step, step);
        self.speed.1 += (self.target.1 - self.speed.1).clamp(-step, step);
        if self.quiet {
            return;
        }
        for (i, fb) in self.cfg.feedback.iter().enumerate() {
            if now - self.last_sent[i] < Duration::from_millis(fb.period_ms as u64) {
                continue;
            }
            self.last_sent[i] = now;
            let mut d = [0u8; 8];
            let counts =
                |turns: f64, f: &super::Field| (turns * self.counts_per_rev / f.scale).floor();
            if let Some(f) = &fb.left_counts {
                f.put_raw(&mut d, counts(self.turns.0, f) as i64);
            }
            if let Some(f) = &fb.right_counts {
                f.put_raw(&mut d, counts(self.turns.1, f) as i64);
            }
            if let Some(f) = &fb.left_speed {
                f.put(&mut d, self.speed.0 * 1000.0);
            }
            if let Some(f) = &fb.right_speed {
                f.put(&mut d, self.speed.1 * 1000.0);
            }
            if let Some(f) = &fb.fault {
                f.put(&mut d, self.fault.is_some());
            }
            if let Some(f) = &fb.fault_code {
                f.put(&mut d, self.fault.unwrap_or(0) as f64);
            }
            if let Some(f) = &fb.enabled {
                f.put(&mut d, self.enabled);
            }
            out.push(Frame::with_id(fb.id, fb.extended, &d[..fb.length as usize]));
        }
    }

    fn wheel_speeds(&self) -> [(Side, f64); 2] {
        [(Side::Left, self.speed.0), (Side::Right, self.speed.1)]
    }

    fn set_wheel_turns(&mut self, left: f64, right: f64) {
        self.turns = (left, right);
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
