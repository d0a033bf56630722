//! The scheduler's makespan against LPT and a lower bound on random deliveries (10–200
//! plates, 2–10 crews), printed as a table: `cargo bench -p planner-yard --bench makespan`.

use planner_yard::schedule::{Crew, Job, lower_bound, lpt, schedule};

fn main() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let setup = 300.0;
    println!(
        "| plates | crews | deliveries | LPT / bound (mean, worst) | ours / bound (mean, worst) | ours better than LPT |"
    );
    println!("|---:|---:|---:|---|---|---:|");
    for &n in &[10usize, 20, 50, 100, 200] {
        for &m in &[2usize, 3, 5, 10] {
            let trials = 50;
            let (mut sl, mut so, mut wl, mut wo, mut better) = (0.0, 0.0, 0.0f64, 0.0f64, 0);
            for _ in 0..trials {
                // Plates of 15–120 min; one in four thick (only crews with the dual probe),
                // one in five crews without it.
                let crews: Vec<Crew> = (0..m)
                    .map(|i| Crew {
                        name: format!("c{i}"),
                        ready_in_s: 0.0,
                    })
                    .collect();
                let dual: Vec<bool> = (0..m).map(|i| i == 0 || next() % 5 != 0).collect();
                let jobs: Vec<Job> = (0..n)
                    .map(|i| {
                        let thick = next() % 4 == 0;
                        Job {
                            id: format!("p{i}"),
                            duration_s: 900.0 + (next() % 6300) as f64,
                            eligible: (0..m).map(|c| !thick || dual[c]).collect(),
                        }
                    })
                    .collect();
                let lb = lower_bound(&jobs, &crews, setup);
                let (a, b) = (
                    lpt(&jobs, &crews, setup).makespan() / lb,
                    schedule(&jobs, &crews, setup).makespan() / lb,
                );
                sl += a;
                so += b;
                wl = wl.max(a);
                wo = wo.max(b);
                if b < a - 1e-9 {
                    better += 1;
                }
            }
            let t = trials as f64;
            println!(
                "| {n} | {m} | {trials} | {:.3}, {:.3} | {:.3}, {:.3} | {better} of {trials} |",
                sl / t,
                wl,
                so / t,
                wo
            );
        }
    }
}
