//! The host side of the frame-map profile: the command frame every cycle (speeds, enable,
//! e-stop, rolling counter), the heartbeat frame, and the watch on the feedback frames.

use super::FrameMapConfig;
use crate::driver::{Io, Link, Motion, NodeReport};
use crate::fault::DriveFault;
use crate::frame::{BusEvent, Frame};
use crate::units::Unwrap;
use std::time::Duration;

/// The frame-map link.
pub struct FrameMap {
    cfg: FrameMapConfig,
    counts_per_rev: f64,
    counter: i64,
    last_heartbeat: Option<Duration>,
    seen: Vec<(u32, Option<Duration>)>,
    left: Unwrap,
    right: Unwrap,
    speeds: (f64, f64),
    fault: Option<i64>,
    enabled: Option<bool>,
    up: bool,
    reset_pending: bool,
    clearing: bool,
}

impl FrameMap {
    /// A link for `cfg`; encoders at `counts_per_rev` per wheel revolution unless `cfg` says.
    pub fn new(cfg: FrameMapConfig, counts_per_rev: f64) -> FrameMap {
        let seen = cfg.alive_ids().into_iter().map(|id| (id, None)).collect();
        FrameMap {
            counts_per_rev: cfg.counts_per_rev.unwrap_or(counts_per_rev),
            cfg,
            counter: 0,
            last_heartbeat: None,
            seen,
            left: Unwrap::default(),
            right: Unwrap::default(),
            speeds: (0.0, 0.0),
            fault: None,
            enabled: None,
            up: false,
            reset_pending: false,
            clearing: false,
        }
    }

    fn command_frame(&mut self, motion: Motion) -> Frame {
        let c = &self.cfg.command;
        let mut d = [0u8; 8];
        let (l, r, enable, estop) = match motion {
            Motion::Run(l, r) => (l * 1000.0, r * 1000.0, true, false),
            Motion::Halt => (0.0, 0.0, true, false),
            Motion::QuickStop => (0.0, 0.0, false, true),
        };
        c.left_speed.put(&mut d, l);
        c.right_speed.put(&mut d, r);
        if let Some(f) = c.enable {
            f.put(&mut d, enable);
        }
        if let Some(f) = c.estop {
            f.put(&mut d, estop);
        }
        if let Some(f) = c.fault_reset {
            f.put(&mut d, std::mem::take(&mut self.reset_pending));
        }
        if let Some(f) = c.counter {
            f.put_raw(&mut d, self.counter);
            self.counter = self.counter.wrapping_add(1);
        }
        Frame::with_id(c.id, c.extended, &d[..c.length as usize])
    }

    fn heartbeat_if_due(&mut self, io: &mut Io) -> Result<(), DriveFault> {
        let Some(h) = &self.cfg.heartbeat else {
            return Ok(());
        };
        let now = io.now();
        if self
            .last_heartbeat
            .is_none_or(|t| now - t >= Duration::from_millis(h.period_ms as u64))
        {
            self.last_heartbeat = Some(now);
            io.send(Frame::with_id(h.id, h.extended, &h.data))?;
        }
        Ok(())
    }

    fn all_seen(&self) -> bool {
        self.seen.iter().all(|(_, t)| t.is_some())
    }
}

impl Link for FrameMap {
    fn bring_up(&mut self, io: &mut Io, clear_faults: bool) -> Result<(), DriveFault> {
        self.up = false;
        for s in &mut self.seen {
            s.1 = None;
        }
        self.left = Unwrap::default();
        self.right = Unwrap::default();
        self.reset_pending = clear_faults;
        self.clearing = clear_faults;
        let mut last_pulse = io.now();
        let deadline = io.now() + Duration::from_millis(self.cfg.enable_timeout_ms as u64);
        let period = Duration::from_millis(10);
        let mut next_command = io.now();
        loop {
            let now = io.now();
            if self.all_seen() && self.fault.is_none() && !self.reset_pending {
                break;
            }
            if now >= deadline {
                if let Some(code) = self.fault {
                    return Err(DriveFault::Crawler { code });
                }
                let missing: Vec<String> = self
                    .seen
                    .iter()
                    .filter(|s| s.1.is_none())
                    .map(|s| format!("0x{:03X}", s.0))
                    .collect();
                return Err(DriveFault::NoAnswer {
                    node: "crawler".into(),
                    what: format!(
                        "no feedback frame {} within {} ms (check power, wiring, bit rate and the frame ids)",
                        missing.join(", "),
                        self.cfg.enable_timeout_ms
                    ),
                });
            }
            if now >= next_command {
                next_command = now + period;
                // The reset is a pulse; repeat it while the crawler still reports the fault.
                if self.clearing && self.fault.is_some() && now - last_pulse >= 10 * period {
                    self.reset_pending = true;
                    last_pulse = now;
                }
                // Powered but still while waiting: the e-stop flag is released only now.
                let f = self.command_frame(Motion::Halt);
                io.send(f)?;
                self.heartbeat_if_due(io)?;
            }
            match io.bus.recv(period.min(deadline - now)) {
                Ok(Some(ev)) => self.handle(&ev, io.now(), false)?,
                Ok(None) => {}
                Err(e) => return Err(DriveFault::Link(e)),
            }
        }
        self.up = true;
        self.clearing = false;
        Ok(())
    }

    fn send(&mut self, io: &mut Io, motion: Motion) -> Result<(), DriveFault> {
        let f = self.command_frame(motion);
        io.send(f)?;
        self.heartbeat_if_due(io)
    }

    fn handle(&mut self, ev: &BusEvent, now: Duration, _running: bool) -> Result<(), DriveFault> {
        let BusEvent::Frame(f) = ev else {
            return Ok(());
        };
        let Some(fb) = self
            .cfg
            .feedback
            .iter()
            .find(|x| x.id == f.id && x.extended == f.extended)
        else {
            return Ok(());
        };
        let d = f.data();
        if let Some(s) = self.seen.iter_mut().find(|s| s.0 == f.id) {
            s.1 = Some(now);
        }
        if let Some(c) = &fb.left_counts {
            self.left.feed(c.raw(d), c.bits as u32);
        }
        if let Some(c) = &fb.right_counts {
            self.right.feed(c.raw(d), c.bits as u32);
        }
        if let Some(s) = &fb.left_speed {
            self.speeds.0 = s.value(d) / 1000.0;
        }
        if let Some(s) = &fb.right_speed {
            self.speeds.1 = s.value(d) / 1000.0;
        }
        if let Some(e) = &fb.enabled {
            self.enabled = Some(e.get(d));
        }
        if let Some(flag) = &fb.fault {
            let code = fb.fault_code.map_or(0, |c| c.value(d).round() as i64);
            if flag.get(d) {
                self.fault = Some(code);
                if self.up || !self.clearing {
                    return Err(DriveFault::Crawler { code });
                }
            } else {
                self.fault = None;
            }
        }
        Ok(())
    }

    fn watch(&mut self, now: Duration) -> Result<(), DriveFault> {
        if !self.up {
            return Ok(());
        }
        let limit = Duration::from_millis(self.cfg.alive_timeout_ms as u64);
        for (id, t) in &self.seen {
            if let Some(t) = t
                && now.saturating_sub(*t) > limit
            {
                self.up = false;
                return Err(DriveFault::FeedbackQuiet {
                    id: *id,
                    silent_ms: (now - *t).as_millis() as u64,
                    limit_ms: limit.as_millis() as u64,
                });
            }
        }
        Ok(())
    }

    fn wheel_turns(&self) -> (f64, f64) {
        let scale = |f: &Option<super::Field>| f.map_or(1.0, |f| f.scale);
        let lc = self.cfg.feedback.iter().find_map(|f| f.left_counts);
        let rc = self.cfg.feedback.iter().find_map(|f| f.right_counts);
        (
            self.left.total() as f64 * scale(&lc) / self.counts_per_rev,
            self.right.total() as f64 * scale(&rc) / self.counts_per_rev,
        )
    }

    fn report(&self) -> Vec<NodeReport> {
        let (l, r) = self.wheel_turns();
        let link = if self.all_seen() {
            "all feedback frames heard".to_string()
        } else {
            "feedback missing".to_string()
        };
        let state = match self.enabled {
            Some(true) => "enabled",
            Some(false) => "disabled",
            None => "enable state not reported",
        };
        ["left", "right"]
            .iter()
            .zip([(l, self.speeds.0), (r, self.speeds.1)])
            .map(|(side, (turns, speed))| NodeReport {
                name: format!("crawler ({side})"),
                link: link.clone(),
                state: state.into(),
                turns,
                speed,
                last_fault: self.fault.map(|c| format!("fault code {c}")),
            })
            .collect()
    }
}
