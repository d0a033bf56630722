//! The safety supervisor: a thread of its own beside the control loop. It hears the loop's
//! heartbeat every tick and stops the drive (a quick stop, on the drive's own thread) the
//! moment the loop falls silent past its limit or an e-stop is asked for (Ctrl-C, SIGTERM,
//! SIGHUP, a ROS 2 `estop`), without waiting for the loop's next tick. A loop that stays silent
//! after that is given up on: `on_stall` is called (the command line ends the process there,
//! its records flushed row by row). A simulated drive on the loop's thread is not stopped from
//! here: its world moves only when the loop commands it, and the loop takes the e-stop at its
//! next tick.
//!
//! Calls into back ends have deadlines of their own ([`super::isolate`]), so the loop falls
//! silent only when the engine itself is held (a disk that blocks a write, a bug).

use super::OnStall;
use super::isolate::Isolated;
use planner_sdk::Drive;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often the supervisor looks.
const PERIOD: Duration = Duration::from_millis(10);
/// How long the supervisor waits for the drive to take its stop.
const STOP_DEADLINE: Duration = Duration::from_millis(500);

struct Shared {
    last_beat: Mutex<Instant>,
    armed: AtomicBool,
    done: AtomicBool,
    limit: Duration,
    tripped: Mutex<Option<String>>,
}

/// The supervisor of one run; stops looking when dropped.
pub struct Supervisor {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

fn quick_stop(drive: &Isolated<Box<dyn Drive>>) {
    let _ = drive.call("estop", STOP_DEADLINE, |d| d.estop());
}

impl Supervisor {
    /// Watches a loop that must beat at least every `limit`, stopping `drive` (when on a
    /// thread of its own) when it does not or when `estop` is set; `on_stall` is called once
    /// if the loop is still silent `limit` after its drive was stopped.
    pub fn start(
        drive: Option<Isolated<Box<dyn Drive>>>,
        estop: Arc<AtomicBool>,
        limit: Duration,
        on_stall: Option<OnStall>,
    ) -> Supervisor {
        let shared = Arc::new(Shared {
            last_beat: Mutex::new(Instant::now()),
            armed: AtomicBool::new(false),
            done: AtomicBool::new(false),
            limit,
            tripped: Mutex::new(None),
        });
        let s = shared.clone();
        let thread = std::thread::Builder::new()
            .name("supervisor".into())
            .spawn(move || {
                let mut estop_sent = false;
                let mut gave_up = false;
                while !s.done.load(Ordering::Relaxed) {
                    std::thread::sleep(PERIOD);
                    if estop.load(Ordering::Relaxed) && !estop_sent {
                        estop_sent = true;
                        drive.iter().for_each(quick_stop);
                    }
                    if !s.armed.load(Ordering::Relaxed) {
                        continue;
                    }
                    let silent = s.last_beat.lock().map(|t| t.elapsed()).unwrap_or_default();
                    if silent <= s.limit {
                        continue;
                    }
                    let first = {
                        let mut t = s.tripped.lock().unwrap_or_else(|e| e.into_inner());
                        let first = t.is_none();
                        t.get_or_insert_with(|| {
                            format!(
                                "control loop silent for {:.0} ms (limit {:.0} ms)",
                                silent.as_secs_f64() * 1e3,
                                s.limit.as_secs_f64() * 1e3
                            )
                        });
                        first
                    };
                    if first {
                        drive.iter().for_each(quick_stop);
                    } else if silent > 2 * s.limit && !gave_up {
                        gave_up = true;
                        if let Some(f) = &on_stall {
                            f(&format!(
                                "the control loop has been silent for {:.1} s; the drive was told to quick-stop",
                                silent.as_secs_f64()
                            ));
                        }
                    }
                }
            })
            .ok();
        Supervisor { shared, thread }
    }

    /// The loop is alive (called every tick).
    pub fn beat(&self) {
        if let Ok(mut t) = self.shared.last_beat.lock() {
            *t = Instant::now();
        }
    }

    /// Watch the heartbeat (from the first tick) or not (while waiting for a start command).
    pub fn arm(&self, on: bool) {
        self.beat();
        self.shared.armed.store(on, Ordering::Relaxed);
    }

    /// Why the supervisor stopped the drive, if it did.
    pub fn tripped(&self) -> Option<String> {
        self.shared
            .tripped
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

impl Drop for Supervisor {
    fn drop(&mut self) {
        self.shared.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use planner_sdk::{EncoderCounts, PluginError, WheelSpeeds};

    /// A drive that counts its quick stops.
    struct Counting(Arc<Mutex<u32>>);

    impl Drive for Counting {
        fn name(&self) -> &str {
            "counting"
        }
        fn command(&mut self, _: WheelSpeeds, _: f64) -> Result<(), PluginError> {
            Ok(())
        }
        fn encoders(&mut self) -> Result<EncoderCounts, PluginError> {
            Ok(EncoderCounts::default())
        }
        fn stop(&mut self) -> Result<(), PluginError> {
            Ok(())
        }
        fn estop(&mut self) -> Result<(), PluginError> {
            *self.0.lock().unwrap() += 1;
            Ok(())
        }
    }

    type Stoppable = Option<Isolated<Box<dyn Drive>>>;

    fn drive() -> (Stoppable, Arc<Mutex<u32>>) {
        let n = Arc::new(Mutex::new(0));
        let m = n.clone();
        let d = Isolated::spawn(
            "drive",
            move || Ok::<Box<dyn Drive>, ()>(Box::new(Counting(m))),
            |d| d.name().to_string(),
        )
        .unwrap();
        (Some(d), n)
    }

    #[test]
    fn a_silent_loop_gets_its_drive_stopped_and_then_given_up_on() {
        let (d, stops) = drive();
        let stalled = Arc::new(Mutex::new(Vec::<String>::new()));
        let s2 = stalled.clone();
        let sup = Supervisor::start(
            d,
            Arc::default(),
            Duration::from_millis(50),
            Some(Arc::new(move |m: &str| s2.lock().unwrap().push(m.into()))),
        );
        sup.arm(true);
        // Beating keeps it quiet.
        for _ in 0..10 {
            std::thread::sleep(Duration::from_millis(10));
            sup.beat();
        }
        assert_eq!(sup.tripped(), None);
        std::thread::sleep(Duration::from_millis(300));
        let why = sup.tripped().expect("tripped");
        assert!(why.starts_with("control loop silent for"), "{why}");
        assert_eq!(*stops.lock().unwrap(), 1);
        assert_eq!(stalled.lock().unwrap().len(), 1);
    }

    #[test]
    fn an_estop_reaches_the_drive_without_the_loop() {
        let (d, stops) = drive();
        let estop = Arc::new(AtomicBool::new(false));
        let sup = Supervisor::start(d, estop.clone(), Duration::from_secs(60), None);
        estop.store(true, Ordering::Relaxed);
        std::thread::sleep(Duration::from_millis(200));
        assert_eq!(*stops.lock().unwrap(), 1);
        // Disarmed (waiting for a start command), silence is no fault.
        assert_eq!(sup.tripped(), None);
    }
}
