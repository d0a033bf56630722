//! A test rig: simulated devices on any bus, in real time, on their own thread. On a vcan
//! interface the rig stands in for the crawler's drives, so that the driver is exercised
//! through the kernel's real SocketCAN stack.

use crate::bus::CanBus;
use crate::clock::{Clock, WallClock};
use crate::frame::BusEvent;
use crate::memory::{Device, IdealWheels, Plant};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// Devices a rig runs; shared with the test, which may inspect them or inject faults.
pub type Devices = Arc<Mutex<Vec<Box<dyn Device + Send>>>>;

/// A running rig.
pub struct Rig {
    /// The devices.
    pub devices: Devices,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Rig {
    /// Runs `devices` on `bus` with ideal wheels of `radius`, stepping timers every `step`.
    pub fn start(
        mut bus: Box<dyn CanBus + Send>,
        devices: Vec<Box<dyn Device + Send>>,
        radius: f64,
        step: Duration,
    ) -> Rig {
        let devices: Devices = Arc::new(Mutex::new(devices));
        let stop = Arc::new(AtomicBool::new(false));
        let (d, s) = (devices.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            let clock = WallClock::new();
            let mut plant = IdealWheels::new(radius);
            let mut last = clock.now();
            while !s.load(Ordering::Relaxed) {
                let mut out = Vec::new();
                match bus.recv(step) {
                    Ok(Some(BusEvent::Frame(f))) => {
                        let now = clock.now();
                        for dev in d.lock().unwrap().iter_mut() {
                            dev.receive(now, &f, &mut out);
                        }
                    }
                    Ok(_) => {}
                    Err(_) => std::thread::sleep(step),
                }
                let now = clock.now();
                if now - last >= step {
                    let dt = (now - last).as_secs_f64();
                    last = now;
                    let mut devs = d.lock().unwrap();
                    let mut sum = [(0.0, 0usize); 2];
                    for dev in devs.iter() {
                        for (side, v) in dev.wheel_speeds() {
                            if v.is_finite() {
                                sum[side as usize].0 += v;
                                sum[side as usize].1 += 1;
                            }
                        }
                    }
                    let mean = |(s, n): (f64, usize)| if n == 0 { 0.0 } else { s / n as f64 };
                    plant.step(mean(sum[0]), mean(sum[1]), dt);
                    let (l, r) = plant.wheel_turns();
                    for dev in devs.iter_mut() {
                        dev.set_wheel_turns(l, r);
                        dev.tick(now, &mut out);
                    }
                }
                for f in out {
                    // A rig frame lost to a full queue is what a real bus would do too.
                    let _ = bus.send(&f);
                }
            }
        });
        Rig {
            devices,
            stop,
            thread: Some(thread),
        }
    }

    /// Runs `f` on device `n`, which must be a `T`.
    pub fn with_device<T: Device, R>(&self, n: usize, f: impl FnOnce(&mut T) -> R) -> R {
        let mut devs = self.devices.lock().unwrap();
        let d = devs[n]
            .as_any_mut()
            .downcast_mut::<T>()
            .expect("device of another type");
        f(d)
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
