//! The recording's messages logged on a thread of its own: encoding, chunking and zstd run
//! beside the control loop instead of in it (they were a sixth of a simulated run's time, the
//! loop waiting on them). One queue and one thread keep the order, so identical runs still
//! write identical files; the queue is bounded, so a writer that falls behind slows the loop
//! and nothing handed over is dropped. Messages go over in batches, a tick's at a time: waking
//! the thread for each one cost more than logging a small one.
//!
//! In a run that goes as fast as the machine allows, the thread runs under Linux's idle
//! scheduling class: it has seconds of slack where the loop has none. On a machine of two
//! cores, its images' zstd held the core the simulator's second band of rows was to render on
//! for a scheduler's slice at a time (a lower nice value does not change that; the idle class
//! is preempted at once), and a simulated run took 10–15 % longer for its images. When the loop
//! keeps every core busy the queue fills and the loop waits, so the writer gets its turn. When
//! other processes keep every core busy, the idle class gets next to nothing (a run of 10 s
//! took over 11 minutes beside two busy loops): once the loop has waited [`HANDOVER`] for room,
//! a writer in the normal class takes over from the idle one, after the batch the idle one is
//! logging (a thread cannot leave the idle class without privileges, so another takes its
//! place). On the wall clock it keeps the normal class: there the loop sleeps between ticks, and
//! another busy process must not starve the writer until a full queue holds the loop past its
//! watchdog.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Batches queued before the loop waits for the writer: a few seconds of a run.
const QUEUE: usize = 64;

/// How long the loop waits for room in the queue before a writer in the normal class takes
/// over from the idle one: an idle writer on a quiet machine logs a batch in a few
/// milliseconds, a starved one in seconds.
const HANDOVER: Duration = Duration::from_millis(50);

type Job = Box<dyn FnOnce() + Send>;

/// The logging thread and its queue.
pub(crate) struct Background {
    tx: Option<SyncSender<Vec<Job>>>,
    /// Jobs not yet handed over.
    batch: Vec<Job>,
    /// The writing threads: the first, and the one in the normal class that took over from it.
    threads: Vec<JoinHandle<()>>,
    /// Messages not logged: their job panicked, or the thread was gone.
    lost: Arc<AtomicU64>,
    /// The queue's end, held by whichever writer takes and logs a batch, so that one taking
    /// over finds the batches in order.
    rx: Arc<Mutex<Receiver<Vec<Job>>>>,
    /// Tells the idle writer to stop after its batch (set when another takes over).
    idle_stop: Option<Arc<AtomicBool>>,
}

/// A writer's loop: take a batch, log it, until the queue closes or `stop` is set.
fn write(rx: &Mutex<Receiver<Vec<Job>>>, failed: &AtomicU64, stop: Option<&AtomicBool>) {
    while !stop.is_some_and(|s| s.load(Ordering::Acquire)) {
        let rx = rx.lock().unwrap_or_else(|e| e.into_inner());
        let Ok(batch) = rx.recv() else { return };
        // A message that cannot be logged costs that message, not the ones after it.
        for job in batch {
            if catch_unwind(AssertUnwindSafe(job)).is_err() {
                failed.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}

/// Puts the calling thread in the idle scheduling class (best effort: elsewhere, or refused,
/// it keeps its class and competes with the loop as any thread does).
fn idle_class() {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: a plain system call on the calling thread (pid 0), with a valid parameter.
        let _ = unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) };
    }
}

impl Background {
    /// Starts the thread, in the idle scheduling class when `idle`.
    pub(crate) fn start(idle: bool) -> std::io::Result<Self> {
        let (tx, rx) = sync_channel::<Vec<Job>>(QUEUE);
        let rx = Arc::new(Mutex::new(rx));
        let lost = Arc::new(AtomicU64::new(0));
        let idle_stop = idle.then(|| Arc::new(AtomicBool::new(false)));
        let (queue, failed, stop) = (rx.clone(), lost.clone(), idle_stop.clone());
        let thread = std::thread::Builder::new()
            .name("recording".into())
            .spawn(move || {
                if idle {
                    idle_class();
                }
                write(&queue, &failed, stop.as_deref());
            })?;
        Ok(Background {
            tx: Some(tx),
            batch: Vec::new(),
            threads: vec![thread],
            lost,
            rx,
            idle_stop,
        })
    }

    /// A writer in the normal class in the idle one's place (see the module's docs); the idle
    /// one stops after its batch. Best effort: without a thread the idle one goes on.
    fn hand_over(&mut self) {
        let Some(stop) = self.idle_stop.take() else {
            return;
        };
        stop.store(true, Ordering::Release);
        let (queue, failed) = (self.rx.clone(), self.lost.clone());
        if let Ok(t) = std::thread::Builder::new()
            .name("recording".into())
            .spawn(move || write(&queue, &failed, None))
        {
            self.threads.push(t);
        } else {
            // Nobody to take over: the idle writer keeps the queue.
            stop.store(false, Ordering::Release);
        }
    }

    /// Whether a writer in the normal class has taken over from the idle one.
    #[cfg(test)]
    fn handed_over(&self) -> bool {
        self.threads.len() > 1
    }

    /// Queues `job` for the thread, in order after everything queued before; it goes over
    /// with the next [`Background::flush`].
    pub(crate) fn run(&mut self, job: impl FnOnce() + Send + 'static) {
        self.batch.push(Box::new(job));
    }

    /// Hands the jobs queued so far to the thread.
    pub(crate) fn flush(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let mut batch = std::mem::take(&mut self.batch);
        let n = batch.len() as u64;
        let Some(tx) = self.tx.clone() else {
            self.lost.fetch_add(n, Ordering::Relaxed);
            return;
        };
        if self.idle_stop.is_some() {
            let since = Instant::now();
            loop {
                match tx.try_send(batch) {
                    Ok(()) => return,
                    Err(TrySendError::Disconnected(_)) => {
                        self.lost.fetch_add(n, Ordering::Relaxed);
                        return;
                    }
                    Err(TrySendError::Full(b)) => batch = b,
                }
                if since.elapsed() >= HANDOVER {
                    self.hand_over();
                    break;
                }
                std::thread::sleep(Duration::from_micros(200));
            }
        }
        if tx.send(batch).is_err() {
            self.lost.fetch_add(n, Ordering::Relaxed);
        }
    }

    /// Waits until everything handed over is logged and stops the thread; an error saying how
    /// many messages are not in the file when some could not be logged.
    pub(crate) fn finish(&mut self) -> std::io::Result<()> {
        self.flush();
        drop(self.tx.take());
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        match self.lost.swap(0, Ordering::Relaxed) {
            0 => Ok(()),
            n => Err(std::io::Error::other(format!(
                "{n} messages could not be logged and are not in the file"
            ))),
        }
    }
}

impl Drop for Background {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn jobs_run_in_the_order_handed_over_and_all_before_finish_returns() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let mut bg = Background::start(true).unwrap();
        for i in 0..(3 * QUEUE) {
            let seen = seen.clone();
            bg.run(move || seen.lock().unwrap().push(i));
            if i % 7 == 0 {
                bg.flush();
            }
        }
        bg.finish().unwrap();
        assert_eq!(*seen.lock().unwrap(), (0..3 * QUEUE).collect::<Vec<_>>());
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn the_writer_takes_only_idle_time_when_asked_to() {
        for (idle, policy) in [(true, libc::SCHED_IDLE), (false, libc::SCHED_OTHER)] {
            let seen = Arc::new(Mutex::new(None));
            let mut bg = Background::start(idle).unwrap();
            let s = seen.clone();
            // SAFETY: a plain system call on the calling thread.
            bg.run(move || *s.lock().unwrap() = Some(unsafe { libc::sched_getscheduler(0) }));
            bg.finish().unwrap();
            assert_eq!(*seen.lock().unwrap(), Some(policy), "idle: {idle}");
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_writer_in_the_normal_class_takes_over_from_an_idle_one_that_makes_no_progress() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let mut bg = Background::start(true).unwrap();
        // The idle writer is held in its first batch as a starved one would be, while the
        // loop fills the queue and more.
        for i in 0..(QUEUE + 8) {
            let seen = seen.clone();
            bg.run(move || {
                if i == 0 {
                    std::thread::sleep(Duration::from_millis(300));
                }
                // SAFETY: a plain system call on the calling thread.
                let policy = unsafe { libc::sched_getscheduler(0) };
                seen.lock().unwrap().push((i, policy));
            });
            bg.flush();
        }
        assert!(bg.handed_over());
        bg.finish().unwrap();
        let seen = seen.lock().unwrap();
        let order: Vec<usize> = seen.iter().map(|&(i, _)| i).collect();
        assert_eq!(order, (0..QUEUE + 8).collect::<Vec<_>>());
        assert_eq!(seen[0].1, libc::SCHED_IDLE);
        assert_eq!(seen.last().unwrap().1, libc::SCHED_OTHER);
    }

    #[test]
    fn a_message_that_cannot_be_logged_is_counted_and_the_later_ones_are_still_logged() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let mut bg = Background::start(true).unwrap();
        for i in 0..6 {
            let seen = seen.clone();
            bg.run(move || {
                if i % 3 == 1 {
                    panic!("message {i} does not encode");
                }
                seen.lock().unwrap().push(i);
            });
        }
        let e = bg.finish().unwrap_err().to_string();
        assert!(e.starts_with("2 messages could not be logged"), "{e}");
        assert_eq!(*seen.lock().unwrap(), vec![0, 2, 3, 5]);
    }
}
