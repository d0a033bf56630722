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
//! keeps every core busy the queue fills and the loop waits, so the writer gets its turn. On
//! the wall clock it keeps the normal class: there the loop sleeps between ticks, and another
//! busy process must not starve the writer until a full queue holds the loop past its watchdog.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{SyncSender, sync_channel};
use std::thread::JoinHandle;

/// Batches queued before the loop waits for the writer: a few seconds of a run.
const QUEUE: usize = 64;

type Job = Box<dyn FnOnce() + Send>;

/// The logging thread and its queue.
pub(crate) struct Background {
    tx: Option<SyncSender<Vec<Job>>>,
    /// Jobs not yet handed over.
    batch: Vec<Job>,
    thread: Option<JoinHandle<()>>,
    /// Messages not logged: their job panicked, or the thread was gone.
    lost: Arc<AtomicU64>,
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
        let lost = Arc::new(AtomicU64::new(0));
        let failed = lost.clone();
        let thread = std::thread::Builder::new()
            .name("recording".into())
            .spawn(move || {
                if idle {
                    idle_class();
                }
                // A message that cannot be logged costs that message, not the ones after it.
                for batch in rx {
                    for job in batch {
                        if catch_unwind(AssertUnwindSafe(job)).is_err() {
                            failed.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                }
            })?;
        Ok(Background {
            tx: Some(tx),
            batch: Vec::new(),
            thread: Some(thread),
            lost,
        })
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
        let batch = std::mem::take(&mut self.batch);
        let n = batch.len() as u64;
        let sent = self.tx.as_ref().is_some_and(|tx| tx.send(batch).is_ok());
        if !sent {
            self.lost.fetch_add(n, Ordering::Relaxed);
        }
    }

    /// Waits until everything handed over is logged and stops the thread; an error saying how
    /// many messages are not in the file when some could not be logged.
    pub(crate) fn finish(&mut self) -> std::io::Result<()> {
        self.flush();
        drop(self.tx.take());
        if let Some(t) = self.thread.take() {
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
