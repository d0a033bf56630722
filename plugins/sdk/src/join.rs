//! Two halves of one computation on two cores, for back ends that run on the loop's thread.
//!
//! [`join`] runs one closure on a helper thread and the other on the caller's, and returns when
//! both are done. There is one helper a process (a plugin library has its own), started by the
//! first join on a machine with a second core. Starting a thread for each half, as a scoped
//! thread does, costs 40–60 µs on a virtual machine, a tenth of a frame's halved render; handing
//! the half to a waiting thread costs about 25 µs, and half that overlaps the caller's half.
//! Between jobs the helper sleeps, after spinning for ten microseconds only (longer spins made
//! runs slower), so it holds no core between frames.
//!
//! A join costs never more than its two halves one after the other: when the helper has not
//! started its half by the time the caller's is done, the caller takes it back and runs it,
//! and a join made while the helper serves another (from another thread, or from inside a
//! half) runs both halves on the caller. What the halves compute therefore must not depend on
//! the thread that runs them. A panic in either half is raised on the caller once both are
//! done.

use std::cell::UnsafeCell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering::*};
use std::sync::{Condvar, Mutex, OnceLock};
use std::thread::{self, Thread};
use std::time::{Duration, Instant};

/// How long the helper spins for a job before it sleeps, and a caller for the helper's half to
/// be done before it sleeps (on a condition variable, which the helper signals). Measured on the receipt example (two-core virtual machine): a
/// longer spin of the helper's made the run slower (150 µs: 10.1–10.8 s, 60 µs: 8.9–10.2 s,
/// 10 µs: 7.8–9.1 s), as a spinning core is one the recording's writer and the hypervisor do not
/// get; a caller that spins 30–80 µs catches most halves that end just after its own.
const HELPER_SPIN: Duration = Duration::from_micros(10);
const CALLER_SPIN: Duration = Duration::from_micros(40);

// The job slot's states: the caller writes the job while FREE and posts it; the helper (or
// the caller, taking it back) claims it by moving it out of POSTED.
const FREE: u8 = 0;
const POSTED: u8 = 1;
const RUNNING: u8 = 2;
const DONE: u8 = 3;

/// A posted half: a closure on the poster's stack, its lifetime erased. The poster waits for
/// it to leave `RUNNING` before that stack frame ends.
type Job = *mut (dyn FnMut() + Send + 'static);

struct Helper {
    /// Held by the caller whose join owns the slot.
    claimed: AtomicBool,
    state: AtomicU8,
    job: UnsafeCell<Option<Job>>,
    /// The helper is about to sleep or sleeping: a poster wakes it.
    sleeping: AtomicBool,
    thread: OnceLock<Thread>,
    /// The caller has stopped spinning for its half to be DONE, and waits on `done`: when
    /// the helper's thread is not running (other processes hold the cores) spinning for it
    /// would only keep it off longer.
    waiting: AtomicBool,
    lock: Mutex<()>,
    done: Condvar,
}

// SAFETY: `job` is written only by the caller holding `claimed` while the state is FREE, and
// read only by whoever moved the state out of POSTED; the state's release and acquire order
// those accesses.
unsafe impl Sync for Helper {}

fn helper() -> Option<&'static Helper> {
    static HELPER: OnceLock<Option<&'static Helper>> = OnceLock::new();
    *HELPER.get_or_init(|| {
        if thread::available_parallelism().map_or(1, |n| n.get()) < 2 {
            return None;
        }
        Helper::start()
    })
}

impl Helper {
    /// A helper and its thread, for the life of the process.
    fn start() -> Option<&'static Helper> {
        let h: &'static Helper = Box::leak(Box::new(Helper {
            claimed: AtomicBool::new(false),
            state: AtomicU8::new(FREE),
            job: UnsafeCell::new(None),
            sleeping: AtomicBool::new(false),
            thread: OnceLock::new(),
            waiting: AtomicBool::new(false),
            lock: Mutex::new(()),
            done: Condvar::new(),
        }));
        let spawned = thread::Builder::new()
            .name("join-helper".into())
            .spawn(move || serve(h))
            .ok()?;
        let _ = h.thread.set(spawned.thread().clone());
        Some(h)
    }
}

/// The helper's loop: spin for a posted job, run it, and sleep when none comes.
fn serve(h: &'static Helper) {
    loop {
        let since = Instant::now();
        let mut took = false;
        while since.elapsed() < HELPER_SPIN {
            if h.state.load(Relaxed) == POSTED
                && h.state
                    .compare_exchange(POSTED, RUNNING, Acquire, Relaxed)
                    .is_ok()
            {
                took = true;
                break;
            }
            for _ in 0..16 {
                std::hint::spin_loop();
            }
        }
        if took {
            // SAFETY: the job was written before POSTED was stored and is this thread's to
            // run until DONE; its poster waits for DONE before its stack frame ends. The job
            // catches its own panic.
            unsafe {
                let job = (*h.job.get()).expect("a posted job");
                (*job)();
            }
            h.state.store(DONE, SeqCst);
            if h.waiting.load(SeqCst) {
                // Under the lock, so that the caller is either waiting or yet to look.
                let _held = h.lock.lock().unwrap_or_else(|e| e.into_inner());
                h.done.notify_one();
            }
            continue;
        }
        h.sleeping.store(true, SeqCst);
        // A job posted before `sleeping` was seen is found here; one posted after wakes us.
        if h.state.load(SeqCst) != POSTED {
            thread::park();
        }
        h.sleeping.store(false, SeqCst);
    }
}

/// Runs `a` on the helper thread and `b` on this one, and returns both results once both are
/// done; or both here, when there is no helper free (see the module's docs).
pub fn join<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    RA: Send,
    B: FnOnce() -> RB,
{
    match helper() {
        Some(h) => h.join(a, b),
        None => (a(), b()),
    }
}

impl Helper {
    fn join<A, B, RA, RB>(&self, a: A, b: B) -> (RA, RB)
    where
        A: FnOnce() -> RA + Send,
        RA: Send,
        B: FnOnce() -> RB,
    {
        if self.claimed.swap(true, Acquire) {
            return (a(), b());
        }
        let mut a = Some(a);
        let mut ra = None;
        let mut half = || {
            let a = a.take().expect("a half runs once");
            ra = Some(panic::catch_unwind(AssertUnwindSafe(a)));
        };
        let job: *mut (dyn FnMut() + Send + '_) = &mut half;
        // SAFETY: only the lifetime changes; this function does not return before the job has
        // run (taken back below, or DONE).
        let job: Job = unsafe { std::mem::transmute(job) };
        // SAFETY: the slot is FREE and ours (`claimed`).
        unsafe { *self.job.get() = Some(job) };
        self.state.store(POSTED, SeqCst);
        if self.sleeping.load(SeqCst)
            && let Some(t) = self.thread.get()
        {
            t.unpark();
        }
        let rb = panic::catch_unwind(AssertUnwindSafe(b));
        if self
            .state
            .compare_exchange(POSTED, FREE, Acquire, Relaxed)
            .is_ok()
        {
            // SAFETY: taken back before the helper claimed it: ours to run.
            unsafe { (*job)() };
        } else {
            let since = Instant::now();
            while self.state.load(Acquire) != DONE {
                if since.elapsed() > CALLER_SPIN {
                    self.waiting.store(true, SeqCst);
                    let mut held = self.lock.lock().unwrap_or_else(|e| e.into_inner());
                    while self.state.load(SeqCst) != DONE {
                        held = self.done.wait(held).unwrap_or_else(|e| e.into_inner());
                    }
                    drop(held);
                    self.waiting.store(false, Relaxed);
                    break;
                }
                std::hint::spin_loop();
            }
            self.state.store(FREE, Relaxed);
        }
        // SAFETY: the job has run; nothing else reads the slot until the next claim.
        unsafe { *self.job.get() = None };
        self.claimed.store(false, Release);
        let ra = ra.expect("the helper's half ran");
        match (ra, rb) {
            (Ok(ra), Ok(rb)) => (ra, rb),
            (Err(e), _) | (_, Err(e)) => panic::resume_unwind(e),
        }
    }
}

/// Where each of `n` parts of a list ends when it is cut into parts of about as much work: the
/// end of part `i` is the first index at which the running sum of `weights` reaches `i + 1`
/// shares of the total; the last part ends at the list's end. Ascending; fewer than `n` ends
/// when the list is shorter. For splitting rows or lines by the pixels they hold, so that two
/// halves of a [`join`] end together.
pub fn cuts<I>(weights: I, n: usize) -> impl Iterator<Item = usize>
where
    I: Iterator<Item = u64> + Clone,
{
    let (total, len) = weights
        .clone()
        .fold((0u64, 0usize), |(t, l), w| (t + w, l + 1));
    let (mut made, mut done) = (0u64, 0u64);
    let n = n as u64;
    weights
        .enumerate()
        .filter_map(move |(i, w)| {
            done += w;
            (made + 1 < n && done * n >= total * (made + 1)).then(|| {
                made += 1;
                i + 1
            })
        })
        .chain(std::iter::once(len))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_share_the_weights_not_the_items() {
        let cut = |w: &[u64], n| cuts(w.iter().copied(), n).collect::<Vec<_>>();
        // Half the weight in the last item: the first half ends before it.
        assert_eq!(cut(&[1, 1, 1, 1, 4], 2), [4, 5]);
        assert_eq!(cut(&[0, 0, 6, 6, 6], 3), [3, 4, 5]);
        // One part, no weight, nothing to cut: still an end at the end.
        assert_eq!(cut(&[3, 3], 1), [2]);
        assert_eq!(cut(&[0, 0, 0], 2), [1, 3]);
        assert_eq!(cut(&[], 2), [0]);
    }

    fn sum(v: &[u64]) -> u64 {
        v.iter().fold(0, |s: u64, x| {
            s.wrapping_add(x.wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(7))
        })
    }

    #[test]
    fn both_halves_run_and_return_their_results() {
        let data: Vec<u64> = (0..200_000).collect();
        let (lo, hi) = data.split_at(77_777);
        let h = Helper::start().unwrap();
        for _ in 0..200 {
            let (a, b) = h.join(|| sum(lo), || sum(hi));
            assert_eq!((a, b), (sum(lo), sum(hi)));
        }
    }

    #[test]
    fn the_halves_write_their_own_parts_of_one_buffer() {
        let mut out = vec![0u32; 10_000];
        let h = Helper::start().unwrap();
        for round in 1..50u32 {
            let (a, b) = out.split_at_mut(3_333);
            h.join(
                || a.iter_mut().for_each(|x| *x = round),
                || b.iter_mut().for_each(|x| *x = round * 2),
            );
            assert!(out[..3_333].iter().all(|&x| x == round));
            assert!(out[3_333..].iter().all(|&x| x == round * 2));
        }
    }

    #[test]
    fn a_join_inside_a_half_and_joins_from_many_threads_still_run_every_half() {
        let h = Helper::start().unwrap();
        let nested = || h.join(|| h.join(|| 1, || 2), || h.join(|| 3, || 4));
        assert_eq!(nested(), ((1, 2), (3, 4)));
        let threads: Vec<_> = (0..4)
            .map(|t| {
                std::thread::spawn(move || {
                    (0..500u64)
                        .map(|i| {
                            let (a, b) = h.join(|| i * t, || i + t);
                            a + b
                        })
                        .sum::<u64>()
                })
            })
            .collect();
        for (t, th) in threads.into_iter().enumerate() {
            let t = t as u64;
            assert_eq!(
                th.join().unwrap(),
                (0..500).map(|i| i * t + i + t).sum::<u64>()
            );
        }
    }

    #[test]
    fn a_panic_in_either_half_reaches_the_caller_after_both_ran() {
        use std::sync::atomic::AtomicUsize;
        let h = Helper::start().unwrap();
        for helper_panics in [true, false] {
            let ran = AtomicUsize::new(0);
            let caught = panic::catch_unwind(AssertUnwindSafe(|| {
                h.join(
                    || {
                        ran.fetch_add(1, SeqCst);
                        if helper_panics {
                            panic!("helper's half");
                        }
                    },
                    || {
                        ran.fetch_add(1, SeqCst);
                        if !helper_panics {
                            panic!("caller's half");
                        }
                    },
                )
            }));
            let message = *caught.unwrap_err().downcast::<&str>().unwrap();
            let expected = if helper_panics {
                "helper's half"
            } else {
                "caller's half"
            };
            assert_eq!(message, expected);
            assert_eq!(ran.load(SeqCst), 2);
        }
        // And the helper serves the next join.
        assert_eq!(h.join(|| 5, || 6), (5, 6));
    }

    #[test]
    fn the_helper_takes_the_half_on_its_own_thread() {
        let h = Helper::start().unwrap();
        let helper = h.thread.get().map(|t| t.id());
        let mut on_helper = 0;
        for _ in 0..100 {
            // The caller's half lasts long enough for the helper to take the other.
            let (id, _) = h.join(
                || thread::current().id(),
                || {
                    let t = Instant::now();
                    while t.elapsed() < Duration::from_micros(500) {
                        std::hint::spin_loop();
                    }
                },
            );
            on_helper += usize::from(Some(id) == helper);
        }
        // The other tests' threads share the cores: now and then the helper is not scheduled
        // in time and the caller takes its half back.
        assert!(
            on_helper >= 50,
            "{on_helper} of 100 halves ran on the helper"
        );
    }

    #[test]
    fn a_caller_done_long_before_the_helper_sleeps_until_it_is_done() {
        let h = Helper::start().unwrap();
        for round in 0..20u64 {
            let started = AtomicBool::new(false);
            let (a, b) = h.join(
                || {
                    started.store(true, SeqCst);
                    std::thread::sleep(Duration::from_millis(2));
                    round * 2
                },
                || {
                    // Until the helper has its half (or a second has gone by).
                    let t = Instant::now();
                    while !started.load(SeqCst) && t.elapsed() < Duration::from_secs(1) {
                        std::hint::spin_loop();
                    }
                    round
                },
            );
            assert_eq!((a, b), (round * 2, round));
        }
        assert!(!h.waiting.load(SeqCst));
    }

    #[test]
    fn the_global_join_runs_both_halves() {
        let (a, b) = join(|| sum(&[1, 2, 3]), || sum(&[4, 5]));
        assert_eq!((a, b), (sum(&[1, 2, 3]), sum(&[4, 5])));
    }
}
