//! The cost of calling a back end on its own thread with a deadline (what a call to hardware or
//! a library pays, eight times a tick) against calling it on the loop's thread (the built-in
//! back ends that are computation only) and in place. Run with
//! `cargo bench -p planner-exec --bench isolate`.

use criterion::{Criterion, criterion_group, criterion_main};
use planner_exec::isolate::{Backend, Inline, Isolated};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut here = 0u64;
    c.bench_function("call in place", |b| {
        b.iter(|| {
            here += 1;
            black_box(here)
        })
    });
    let inline = Backend::Inline(Inline::make(|| Ok::<u64, ()>(0), |_| "counter".into()).unwrap());
    c.bench_function("call on the loop's thread (inline)", |b| {
        b.iter(|| {
            inline
                .call("add", Duration::from_millis(500), |n| {
                    *n += 1;
                    *n
                })
                .unwrap()
        })
    });
    let there = Isolated::spawn("bench", || Ok::<u64, ()>(0), |_| "counter".into()).unwrap();
    c.bench_function("call on the back end's thread, 500 ms deadline", |b| {
        b.iter(|| {
            there
                .call("add", Duration::from_millis(500), |n| {
                    *n += 1;
                    *n
                })
                .unwrap()
        })
    });
    // A depth frame's worth of data handed over and back, as a localize call does.
    let frame = vec![0u16; 848 * 480];
    let holder = Isolated::spawn("bench", || Ok::<u64, ()>(0), |_| "frames".into()).unwrap();
    c.bench_function(
        "hand an 848x480 frame to the back end's thread and back",
        |b| {
            b.iter(|| {
                let f = frame.clone();
                holder
                    .call("take", Duration::from_millis(500), move |_| f.len())
                    .unwrap()
            })
        },
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}
criterion_main!(benches);
