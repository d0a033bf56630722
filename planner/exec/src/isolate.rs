//! Back ends on threads of their own, called with a deadline: a plugin call that blocks (a
//! library stuck in a syscall, a camera that never answers) cannot hold the control loop, which
//! gets `Stuck` back after the deadline and stops the crawler through the drive's own thread.
//!
//! Each back end is created on its thread and never leaves it, so a back end need not be `Send`
//! (a RealSense pipeline, a library's instance). A stuck thread is abandoned: it keeps its back
//! end (and the library it came from) until the process exits, and every later call on it fails
//! at once. A panic in a call is caught here and reported as the call's failure.
//!
//! A back end that is computation only (the simulator's camera, drive and probe, the built-in
//! localizer: no I/O, no wait, no code from a library) gains nothing from a thread and pays two
//! thread wake-ups a call, eight calls a tick. It runs [`Backend::Inline`], on the loop's own
//! thread, with its panics still caught. The loop's heartbeat is still watched: a call that
//! never returned would silence it, and a simulated world does not move while its loop is held.

use planner_sdk::abi::panic_message;
use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender};
use std::time::{Duration, Instant};
use thiserror::Error;

type Job<T> = Box<dyn FnOnce(&mut T) + Send>;

/// How often a wait that can be interrupted looks at its flag.
const INTERRUPT_POLL: Duration = Duration::from_millis(20);

/// Why an isolated call gave no answer.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CallError {
    /// The call did not return within its deadline; the back end is abandoned.
    #[error("{call} did not return within {ms} ms")]
    Stuck {
        /// The call.
        call: &'static str,
        /// Its deadline, ms.
        ms: u64,
    },
    /// An earlier call got stuck; the back end takes no more calls.
    #[error("{call} not made: an earlier call ({earlier}) is still stuck")]
    Abandoned {
        /// The call.
        call: &'static str,
        /// The stuck one.
        earlier: &'static str,
    },
    /// The wait for the answer was cut short by an e-stop; the back end is abandoned.
    #[error("{call} interrupted by an e-stop")]
    Interrupted {
        /// The call.
        call: &'static str,
    },
    /// The call panicked.
    #[error("{call} panicked: {message}")]
    Panicked {
        /// The call.
        call: &'static str,
        /// The panic's message.
        message: String,
    },
}

/// A back end living on its own thread.
pub struct Isolated<T> {
    jobs: SyncSender<Job<T>>,
    name: String,
    /// Set once a call got stuck (shared by the handles of one back end).
    stuck: Arc<std::sync::Mutex<Option<&'static str>>>,
    /// When set, a wait for an answer ends early (this handle only).
    interrupt: Option<Arc<AtomicBool>>,
}

impl<T> Clone for Isolated<T> {
    fn clone(&self) -> Self {
        Isolated {
            jobs: self.jobs.clone(),
            name: self.name.clone(),
            stuck: self.stuck.clone(),
            interrupt: self.interrupt.clone(),
        }
    }
}

impl<T: 'static> Isolated<T> {
    /// Creates a back end with `make` on a new thread named `thread`, and names it by what
    /// `name` says of it there. `make`'s error (or panic) comes back as this call's error.
    pub fn spawn<E: Send + 'static>(
        thread: &str,
        make: impl FnOnce() -> Result<T, E> + Send + 'static,
        name: impl FnOnce(&T) -> String + Send + 'static,
    ) -> Result<Isolated<T>, SpawnError<E>> {
        // A bounded queue: the loop and the supervisor are its only writers.
        let (jobs, rx) = mpsc::sync_channel::<Job<T>>(8);
        let (ready_tx, ready) = mpsc::sync_channel::<Result<String, SpawnError<E>>>(1);
        std::thread::Builder::new()
            .name(thread.into())
            .spawn(move || {
                let made = catch_unwind(AssertUnwindSafe(make));
                let mut backend = match made {
                    Ok(Ok(b)) => b,
                    Ok(Err(e)) => {
                        let _ = ready_tx.send(Err(SpawnError::Failed(e)));
                        return;
                    }
                    Err(p) => {
                        let _ = ready_tx.send(Err(SpawnError::Panicked(panic_message(p))));
                        return;
                    }
                };
                let _ = ready_tx.send(Ok(name(&backend)));
                while let Ok(job) = rx.recv() {
                    job(&mut backend);
                }
            })
            .map_err(|e| SpawnError::Thread(e.to_string()))?;
        let name = ready
            .recv()
            .map_err(|_| SpawnError::Thread("the back end's thread ended".into()))??;
        Ok(Isolated {
            jobs,
            name,
            stuck: Arc::default(),
            interrupt: None,
        })
    }

    /// Waits on this handle end as soon as `flag` is set (an e-stop), instead of at their
    /// deadline.
    pub fn interrupt_on(&mut self, flag: Arc<AtomicBool>) {
        self.interrupt = Some(flag);
    }

    /// The back end's own name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Whether a call got stuck on this back end.
    pub fn stuck(&self) -> Option<&'static str> {
        *self.stuck.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Runs `f` on the back end's thread and waits at most `within` for its answer.
    pub fn call<R: Send + 'static>(
        &self,
        call: &'static str,
        within: Duration,
        f: impl FnOnce(&mut T) -> R + Send + 'static,
    ) -> Result<R, CallError> {
        if let Some(earlier) = self.stuck() {
            return Err(CallError::Abandoned { call, earlier });
        }
        let (tx, rx) = mpsc::sync_channel::<Result<R, String>>(1);
        let job: Job<T> = Box::new(move |b: &mut T| {
            let r = catch_unwind(AssertUnwindSafe(|| f(b))).map_err(panic_message);
            let _ = tx.send(r);
        });
        let ms = within.as_millis() as u64;
        if self.jobs.try_send(job).is_err() {
            // A full queue means the thread has not taken the calls before this one.
            self.mark(call);
            return Err(CallError::Stuck { call, ms });
        }
        let until = Instant::now() + within;
        loop {
            let left = until.saturating_duration_since(Instant::now());
            let slice = match &self.interrupt {
                Some(_) => left.min(INTERRUPT_POLL),
                None => left,
            };
            match rx.recv_timeout(slice) {
                Ok(Ok(r)) => return Ok(r),
                Ok(Err(message)) => return Err(CallError::Panicked { call, message }),
                Err(RecvTimeoutError::Timeout) if left > slice => {
                    if self
                        .interrupt
                        .as_ref()
                        .is_some_and(|f| f.load(Ordering::Relaxed))
                    {
                        self.mark(call);
                        return Err(CallError::Interrupted { call });
                    }
                }
                Err(RecvTimeoutError::Timeout) => {
                    self.mark(call);
                    return Err(CallError::Stuck { call, ms });
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(CallError::Panicked {
                        call,
                        message: "the back end's thread ended".into(),
                    });
                }
            }
        }
    }

    fn mark(&self, call: &'static str) {
        self.stuck
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get_or_insert(call);
    }
}

/// A back end as the loop calls it: on a thread of its own or on the loop's.
pub enum Backend<T> {
    /// On a thread of its own, each call with a deadline.
    Isolated(Isolated<T>),
    /// On the caller's thread: for back ends that are computation only (see the module's doc).
    Inline(Inline<T>),
}

impl<T> Clone for Backend<T> {
    fn clone(&self) -> Self {
        match self {
            Backend::Isolated(b) => Backend::Isolated(b.clone()),
            Backend::Inline(b) => Backend::Inline(b.clone()),
        }
    }
}

impl<T: 'static> Backend<T> {
    /// Runs `f` on the back end; an isolated one is waited for at most `within`.
    pub fn call<R: Send + 'static>(
        &self,
        call: &'static str,
        within: Duration,
        f: impl FnOnce(&mut T) -> R + Send + 'static,
    ) -> Result<R, CallError> {
        match self {
            Backend::Isolated(b) => b.call(call, within, f),
            Backend::Inline(b) => b.call(call, f),
        }
    }

    /// The back end's own name.
    pub fn name(&self) -> &str {
        match self {
            Backend::Isolated(b) => b.name(),
            Backend::Inline(b) => &b.name,
        }
    }

    /// Waits on this handle end as soon as `flag` is set; an inline back end has no wait.
    pub fn interrupt_on(&mut self, flag: Arc<AtomicBool>) {
        if let Backend::Isolated(b) = self {
            b.interrupt_on(flag);
        }
    }

    /// The handle of a back end on a thread of its own, which another thread can call.
    pub fn isolated(&self) -> Option<&Isolated<T>> {
        match self {
            Backend::Isolated(b) => Some(b),
            Backend::Inline(_) => None,
        }
    }
}

/// A back end on the loop's own thread.
pub struct Inline<T> {
    value: Rc<RefCell<T>>,
    name: String,
}

impl<T> Clone for Inline<T> {
    fn clone(&self) -> Self {
        Inline {
            value: self.value.clone(),
            name: self.name.clone(),
        }
    }
}

impl<T> Inline<T> {
    /// Creates a back end with `make` here; its error (or panic) comes back as this call's.
    pub fn make<E>(
        make: impl FnOnce() -> Result<T, E>,
        name: impl FnOnce(&T) -> String,
    ) -> Result<Inline<T>, SpawnError<E>> {
        match catch_unwind(AssertUnwindSafe(make)) {
            Ok(Ok(b)) => Ok(Inline {
                name: name(&b),
                value: Rc::new(RefCell::new(b)),
            }),
            Ok(Err(e)) => Err(SpawnError::Failed(e)),
            Err(p) => Err(SpawnError::Panicked(panic_message(p))),
        }
    }

    fn call<R>(&self, call: &'static str, f: impl FnOnce(&mut T) -> R) -> Result<R, CallError> {
        // A call made from within a call on the same back end is refused, not a second borrow.
        let Ok(mut b) = self.value.try_borrow_mut() else {
            return Err(CallError::Panicked {
                call,
                message: "called from within one of its own calls".into(),
            });
        };
        catch_unwind(AssertUnwindSafe(|| f(&mut b))).map_err(|p| CallError::Panicked {
            call,
            message: panic_message(p),
        })
    }
}

/// Why a back end could not be created on its thread.
#[derive(Debug, Error)]
pub enum SpawnError<E> {
    /// Its constructor failed.
    #[error(transparent)]
    Failed(E),
    /// Its constructor panicked.
    #[error("panicked while being created: {0}")]
    Panicked(String),
    /// No thread could be started for it.
    #[error("cannot start its thread: {0}")]
    Thread(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counter() -> Isolated<u32> {
        Isolated::spawn("test", || Ok::<_, ()>(0u32), |_| "counter".into()).unwrap()
    }

    #[test]
    fn calls_run_in_order_on_the_back_end_thread() {
        let c = counter();
        let here = std::thread::current().id();
        for i in 1..=3 {
            let (n, there) = c
                .call("add", Duration::from_secs(5), |n| {
                    *n += 1;
                    (*n, std::thread::current().id())
                })
                .unwrap();
            assert_eq!(n, i);
            assert_ne!(there, here);
        }
        assert_eq!(c.name(), "counter");
    }

    #[test]
    fn a_call_that_blocks_is_stuck_after_its_deadline_and_later_calls_fail_at_once() {
        let c = counter();
        let t = std::time::Instant::now();
        let e = c
            .call("block", Duration::from_millis(50), |_| {
                std::thread::sleep(Duration::from_secs(3600))
            })
            .unwrap_err();
        assert_eq!(
            e,
            CallError::Stuck {
                call: "block",
                ms: 50
            }
        );
        assert!(t.elapsed() < Duration::from_secs(5));
        let e = c.call("next", Duration::from_secs(5), |n| *n).unwrap_err();
        assert_eq!(
            e,
            CallError::Abandoned {
                call: "next",
                earlier: "block"
            }
        );
    }

    #[test]
    fn an_estop_cuts_a_wait_short_long_before_its_deadline() {
        let mut c = counter();
        let flag = Arc::new(AtomicBool::new(false));
        c.interrupt_on(flag.clone());
        let f = flag.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(100));
            f.store(true, Ordering::Relaxed);
        });
        let t = Instant::now();
        let e = c
            .call("block", Duration::from_secs(3600), |_| {
                std::thread::sleep(Duration::from_secs(3600))
            })
            .unwrap_err();
        assert_eq!(e, CallError::Interrupted { call: "block" });
        assert!(t.elapsed() < Duration::from_secs(60));
    }

    #[test]
    fn an_inline_back_end_runs_on_the_callers_thread_and_survives_a_panicking_call() {
        let b = Backend::Inline(Inline::make(|| Ok::<_, ()>(0u32), |_| "counter".into()).unwrap());
        let here = std::thread::current().id();
        let (n, there) = b
            .call("add", Duration::from_secs(5), |n| {
                *n += 1;
                (*n, std::thread::current().id())
            })
            .unwrap();
        assert_eq!((n, there), (1, here));
        survives_a_panicking_call(&b, 1);
        assert_eq!((b.name(), b.isolated().is_none()), ("counter", true));
        // A call from within a call is an error, not a double borrow.
        let Backend::Inline(b) = b else {
            unreachable!()
        };
        let inner = b
            .call("outer", |_| b.call("inner", |n| *n).unwrap_err())
            .unwrap();
        assert!(
            matches!(inner, CallError::Panicked { call: "inner", .. }),
            "{inner:?}"
        );
        let made = Inline::<u32>::make(
            || -> Result<u32, ()> { panic!("no bus") },
            |_| String::new(),
        );
        assert!(matches!(made, Err(SpawnError::Panicked(m)) if m == "no bus"));
    }

    /// A panic in a call on `b` is that call's error, and `b` (holding `n`) answers the next.
    fn survives_a_panicking_call(b: &Backend<u32>, n: u32) {
        let e = b
            .call("boom", Duration::from_secs(5), |_| -> u32 {
                panic!("bad frame")
            })
            .unwrap_err();
        assert!(matches!(e, CallError::Panicked { message, .. } if message == "bad frame"));
        assert_eq!(b.call("read", Duration::from_secs(5), |n| *n).unwrap(), n);
    }

    #[test]
    fn a_panic_in_a_call_or_in_the_constructor_is_an_error_not_a_crash() {
        survives_a_panicking_call(&Backend::Isolated(counter()), 0);
        let made = Isolated::<u32>::spawn(
            "test",
            || -> Result<u32, ()> { panic!("no bus") },
            |_| String::new(),
        );
        assert!(matches!(made, Err(SpawnError::Panicked(m)) if m == "no bus"));
        let made = Isolated::<u32>::spawn("test", || Err::<u32, _>("no device"), |_| String::new());
        assert!(matches!(made, Err(SpawnError::Failed("no device"))));
    }
}
