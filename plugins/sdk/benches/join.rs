//! What handing half of a computation to another core costs: a scoped thread started for it
//! (as the renderer did), against [`planner_sdk::join::join`]'s waiting helper; and two halves
//! of 100 µs of work each, joined (the helper spinning, or asleep as it is in a run after the
//! rest of a frame's work), against the 200 µs one after the other.

use criterion::{Criterion, criterion_group, criterion_main};
use planner_sdk::join::join;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Busy work for `us` microseconds.
fn work(us: u64) -> u64 {
    let (t, mut x) = (Instant::now(), 1u64);
    while t.elapsed() < Duration::from_micros(us) {
        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    }
    x
}

fn handover(c: &mut Criterion) {
    c.bench_function("a scoped thread for a half of 20 us", |b| {
        b.iter(|| {
            std::thread::scope(|s| {
                let h = s.spawn(|| work(20));
                black_box((work(20), h.join().unwrap()))
            })
        })
    });
    c.bench_function("join of two halves of 20 us", |b| {
        b.iter(|| black_box(join(|| work(20), || work(20))))
    });
    c.bench_function("join of two halves of 100 us", |b| {
        b.iter(|| black_box(join(|| work(100), || work(100))))
    });
    // As in a run: the helper has gone to sleep during the rest of the frame's work.
    c.bench_function("join of two halves of 100 us, the helper asleep", |b| {
        b.iter_custom(|iters| {
            let mut took = Duration::ZERO;
            for _ in 0..iters {
                black_box(work(300));
                let t = Instant::now();
                black_box(join(|| work(100), || work(100)));
                took += t.elapsed();
            }
            took
        })
    });
    c.bench_function("two halves of 100 us one after the other", |b| {
        b.iter(|| black_box((work(100), work(100))))
    });
}

criterion_group!(benches, handover);
criterion_main!(benches);
