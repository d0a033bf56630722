//! The yard's scheduling problem: plates (jobs) on crews (machines), each move of a crawler
//! onto a plate costing a set-up time, a plate only on a crew whose kit can inspect it. The
//! objective is the delivery's makespan (when the last plate is done).
//!
//! `lpt` is the classical baseline (longest processing time first onto the crew that finishes
//! it soonest: within 4/3 of the optimum on identical crews); `schedule` starts from it and
//! improves it by moving and swapping plates off the crew that finishes last while that lowers
//! the pair's later finish, so it is never worse than LPT. `lower_bound` is what no schedule can
//! beat, for the benchmark's ratios.

use std::collections::BTreeSet;

/// A plate waiting to be inspected.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Its queue entry.
    pub id: String,
    /// Expected inspection time, s (from the plan).
    pub duration_s: f64,
    /// For each crew (same order as the crews given), whether its kit can inspect it.
    pub eligible: Vec<bool>,
}

/// A crew with its crawler.
#[derive(Debug, Clone, PartialEq)]
pub struct Crew {
    /// The crawler's name.
    pub name: String,
    /// Seconds from now until it is free (what is left of the plate it is on).
    pub ready_in_s: f64,
}

/// Which crew does which plates, in order, and when each crew is done.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// Per crew, the indexes of its jobs in the order it does them.
    pub queues: Vec<Vec<usize>>,
    /// Per crew, seconds from now until its last plate is done.
    pub finish_s: Vec<f64>,
    /// Jobs no crew present can inspect (indexes).
    pub unassignable: Vec<usize>,
}

impl Schedule {
    /// When the last plate is done, s from now.
    pub fn makespan(&self) -> f64 {
        self.finish_s.iter().copied().fold(0.0, f64::max)
    }
}

fn cost(j: &Job, setup_s: f64) -> f64 {
    j.duration_s + setup_s
}

/// Longest processing time first: each plate, longest first, to the eligible crew that would
/// finish it soonest.
pub fn lpt(jobs: &[Job], crews: &[Crew], setup_s: f64) -> Schedule {
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    // Ties by id, so the same queue always gives the same schedule.
    order.sort_by(|&a, &b| {
        jobs[b]
            .duration_s
            .total_cmp(&jobs[a].duration_s)
            .then_with(|| jobs[a].id.cmp(&jobs[b].id))
    });
    let mut queues = vec![Vec::new(); crews.len()];
    let mut finish: Vec<f64> = crews.iter().map(|c| c.ready_in_s.max(0.0)).collect();
    let mut unassignable = Vec::new();
    for i in order {
        let best = (0..crews.len())
            .filter(|&c| jobs[i].eligible.get(c).copied().unwrap_or(false))
            .min_by(|&a, &b| finish[a].total_cmp(&finish[b]).then(a.cmp(&b)));
        match best {
            Some(c) => {
                finish[c] += cost(&jobs[i], setup_s);
                queues[c].push(i);
            }
            None => unassignable.push(i),
        }
    }
    Schedule {
        queues,
        finish_s: finish,
        unassignable,
    }
}

/// LPT, then improved: while the crew that finishes last can hand a plate to another eligible
/// crew, or swap one for a shorter one of another crew, so that the later of the two finishes
/// sooner, do the best such move. Each move lowers the sum of squared finishes, so it ends.
pub fn schedule(jobs: &[Job], crews: &[Crew], setup_s: f64) -> Schedule {
    let mut s = lpt(jobs, crews, setup_s);
    if crews.len() < 2 {
        return s;
    }
    let ok = |j: usize, c: usize| jobs[j].eligible.get(c).copied().unwrap_or(false);
    // Bounded well above what the instances of a yard need (a move takes O(n) to find).
    for _ in 0..10 * jobs.len().max(1) {
        let worst = (0..crews.len())
            .max_by(|&a, &b| s.finish_s[a].total_cmp(&s.finish_s[b]).then(b.cmp(&a)))
            .unwrap_or(0);
        let top = s.finish_s[worst];
        // (new later finish of the pair, crew, position in worst, position in other or none)
        let mut best: Option<(f64, usize, usize, Option<usize>)> = None;
        for (pi, &j) in s.queues[worst].iter().enumerate() {
            let pj = cost(&jobs[j], setup_s);
            for other in (0..crews.len()).filter(|&c| c != worst) {
                if ok(j, other) {
                    let later = (top - pj).max(s.finish_s[other] + pj);
                    if later < top - 1e-9 && best.is_none_or(|b| later < b.0) {
                        best = Some((later, other, pi, None));
                    }
                }
                for (qi, &k) in s.queues[other].iter().enumerate() {
                    let pk = cost(&jobs[k], setup_s);
                    if pk >= pj || !ok(j, other) || !ok(k, worst) {
                        continue;
                    }
                    let later = (top - pj + pk).max(s.finish_s[other] - pk + pj);
                    if later < top - 1e-9 && best.is_none_or(|b| later < b.0) {
                        best = Some((later, other, pi, Some(qi)));
                    }
                }
            }
        }
        let Some((_, other, pi, swap)) = best else {
            break;
        };
        let j = s.queues[worst].remove(pi);
        let pj = cost(&jobs[j], setup_s);
        s.finish_s[worst] -= pj;
        s.finish_s[other] += pj;
        if let Some(qi) = swap {
            let k = s.queues[other].remove(qi);
            let pk = cost(&jobs[k], setup_s);
            s.finish_s[other] -= pk;
            s.finish_s[worst] += pk;
            s.queues[worst].push(k);
        }
        s.queues[other].push(j);
    }
    // Longest first on each crew: the order does not change the makespan, and a long plate
    // left to last is the one most likely to overrun.
    for q in &mut s.queues {
        q.sort_by(|&a, &b| {
            jobs[b]
                .duration_s
                .total_cmp(&jobs[a].duration_s)
                .then_with(|| jobs[a].id.cmp(&jobs[b].id))
        });
    }
    s
}

/// A makespan no schedule can beat: the longest plate on its soonest eligible crew; and for
/// every set of crews that some plate is restricted to, the work only those crews can do spread
/// evenly over them.
pub fn lower_bound(jobs: &[Job], crews: &[Crew], setup_s: f64) -> f64 {
    let ready = |c: usize| crews[c].ready_in_s.max(0.0);
    let mut lb: f64 = 0.0;
    let mut sets: BTreeSet<Vec<usize>> = BTreeSet::new();
    for j in jobs {
        let set: Vec<usize> = (0..crews.len())
            .filter(|&c| j.eligible.get(c).copied().unwrap_or(false))
            .collect();
        if let Some(r) = set.iter().map(|&c| ready(c)).min_by(f64::total_cmp) {
            lb = lb.max(r + cost(j, setup_s));
            sets.insert(set);
        }
    }
    sets.insert((0..crews.len()).collect());
    for set in sets {
        if set.is_empty() {
            continue;
        }
        let work: f64 = jobs
            .iter()
            .filter(|j| {
                (0..crews.len()).any(|c| j.eligible.get(c).copied().unwrap_or(false))
                    && (0..crews.len())
                        .all(|c| !j.eligible.get(c).copied().unwrap_or(false) || set.contains(&c))
            })
            .map(|j| cost(j, setup_s))
            .sum();
        let busy: f64 = set.iter().map(|&c| ready(c)).sum();
        lb = lb.max((work + busy) / set.len() as f64);
    }
    lb
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(id: &str, d: f64, eligible: &[bool]) -> Job {
        Job {
            id: id.into(),
            duration_s: d,
            eligible: eligible.to_vec(),
        }
    }

    fn crews(n: usize) -> Vec<Crew> {
        (0..n)
            .map(|i| Crew {
                name: format!("c{i}"),
                ready_in_s: 0.0,
            })
            .collect()
    }

    #[test]
    fn lpts_worst_case_is_mended_to_the_optimum() {
        // Graham's tight instance for m = 2: 3,3,2,2,2 -> LPT 7, optimum 6.
        let all = [true, true];
        let jobs: Vec<Job> = [3.0, 3.0, 2.0, 2.0, 2.0]
            .iter()
            .enumerate()
            .map(|(i, &d)| job(&format!("p{i}"), d, &all))
            .collect();
        let c = crews(2);
        assert_eq!(lpt(&jobs, &c, 0.0).makespan(), 7.0);
        let s = schedule(&jobs, &c, 0.0);
        assert_eq!(s.makespan(), 6.0);
        assert_eq!(lower_bound(&jobs, &c, 0.0), 6.0);
        let mut all_jobs: Vec<usize> = s.queues.concat();
        all_jobs.sort();
        assert_eq!(all_jobs, vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn a_plate_goes_only_to_a_crew_that_can_inspect_it() {
        // The thick plates only on crew 1, however idle crew 0 is.
        let jobs = vec![
            job("thick-a", 100.0, &[false, true]),
            job("thick-b", 100.0, &[false, true]),
            job("thin", 10.0, &[true, true]),
            job("nobody", 10.0, &[false, false]),
        ];
        let s = schedule(&jobs, &crews(2), 5.0);
        assert!(s.queues[0].iter().all(|&j| jobs[j].eligible[0]));
        assert_eq!(s.queues[1].len(), 2);
        assert_eq!(s.queues[0], vec![2]);
        assert_eq!(s.unassignable, vec![3]);
        assert_eq!(s.makespan(), 210.0);
        assert_eq!(lower_bound(&jobs, &crews(2), 5.0), 210.0);
    }

    #[test]
    fn a_busy_crew_counts_from_when_it_is_free() {
        let jobs = vec![job("a", 10.0, &[true, true]), job("b", 10.0, &[true, true])];
        let mut c = crews(2);
        c[0].ready_in_s = 100.0;
        let s = schedule(&jobs, &c, 0.0);
        assert_eq!(s.queues[0], Vec::<usize>::new());
        assert_eq!(s.finish_s[1], 20.0);
        // The delivery is done when the plate under way is.
        assert_eq!(s.makespan(), 100.0);
    }

    #[test]
    fn never_worse_than_lpt_and_never_below_the_bound() {
        let mut seed = 7u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..200 {
            let m = 2 + (next() % 5) as usize;
            let n = 5 + (next() % 40) as usize;
            let jobs: Vec<Job> = (0..n)
                .map(|i| {
                    let mut e: Vec<bool> = (0..m).map(|_| next() % 4 != 0).collect();
                    e[(next() % m as u64) as usize] = true;
                    job(&format!("p{i}"), 600.0 + (next() % 6000) as f64, &e)
                })
                .collect();
            let c = crews(m);
            let (a, b) = (lpt(&jobs, &c, 300.0), schedule(&jobs, &c, 300.0));
            assert!(b.makespan() <= a.makespan() + 1e-6);
            assert!(b.makespan() >= lower_bound(&jobs, &c, 300.0) - 1e-6);
            assert_eq!(b.queues.iter().map(Vec::len).sum::<usize>(), n);
        }
    }
}
