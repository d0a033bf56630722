//! Time for the executor: simulated time advances as fast as the machine allows; on hardware
//! the loop waits for the wall clock.

use std::time::{Duration, Instant};

/// A clock the control loop runs on.
pub trait Clock {
    /// Seconds since the run started.
    fn now(&self) -> f64;
    /// Waits until `t` seconds since the start (simulated clocks just jump there).
    fn wait_until(&mut self, t: f64);
    /// Whether this is the wall clock: deadlines are then kept on it; a simulated run's
    /// deadlines are on its own time.
    fn is_wall(&self) -> bool {
        false
    }
}

/// Simulated time.
#[derive(Debug, Default)]
pub struct SimClock {
    t: f64,
}

impl Clock for SimClock {
    fn now(&self) -> f64 {
        self.t
    }
    fn wait_until(&mut self, t: f64) {
        self.t = self.t.max(t);
    }
}

/// The wall clock.
#[derive(Debug)]
pub struct WallClock {
    start: Instant,
    unix_ns: i64,
}

impl Default for WallClock {
    fn default() -> Self {
        WallClock {
            start: Instant::now(),
            unix_ns: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as i64),
        }
    }
}

impl WallClock {
    /// Nanoseconds since the Unix epoch at run time 0: what stamps for other tools are
    /// counted from, so that they agree with the pace the loop keeps.
    pub fn unix_ns_at_start(&self) -> i64 {
        self.unix_ns
    }
}

impl Clock for WallClock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
    fn is_wall(&self) -> bool {
        true
    }
    fn wait_until(&mut self, t: f64) {
        let now = self.now();
        if t > now {
            std::thread::sleep(Duration::from_secs_f64(t - now));
        }
    }
}

/// A clock that reads `offset` seconds ahead of another: a resumed run goes on from the mission
/// time its last session reached, so that its records' times keep increasing.
pub struct Offset<'a> {
    /// The clock the loop waits on.
    pub inner: &'a mut dyn Clock,
    /// Mission time at the inner clock's 0, s.
    pub offset: f64,
}

impl Clock for Offset<'_> {
    fn now(&self) -> f64 {
        self.inner.now() + self.offset
    }
    fn wait_until(&mut self, t: f64) {
        self.inner.wait_until(t - self.offset);
    }
    fn is_wall(&self) -> bool {
        self.inner.is_wall()
    }
}
