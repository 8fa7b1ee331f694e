//! What a campaign costs in time: jobs balanced longest first over workers
//! or array tasks (LPT), the makespan of a pool and of a Slurm array, the
//! critical path of a plan, and the time left of a running campaign from the
//! speed it has shown. The speed of a scene before anything ran is
//! `calibrate.rs`'s.

use crate::store::{JobRow, JobStatus};

/// Jobs (by index into `costs`) for each of `tasks` tasks, balanced by cost:
/// longest first onto the least loaded task (LPT, within 4/3 of the best).
/// Ties go to the lower task, so the assignment is a function of the costs.
pub fn assign(costs: &[f64], tasks: usize) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
    let mut load = vec![0.0f64; tasks.max(1)];
    let mut out = vec![Vec::new(); tasks.max(1)];
    for k in order {
        let t = (0..load.len())
            .min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b)))
            .expect("one task");
        load[t] += costs[k];
        out[t].push(k);
    }
    out
}

/// The makespan of jobs of the given durations on `workers` workers, longest
/// first (as `sweep run` and each array task order them).
pub fn makespan(durations: &[f64], workers: usize) -> f64 {
    let groups = assign(durations, workers);
    groups
        .iter()
        .map(|g| g.iter().map(|&k| durations[k]).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The makespan of an array of `tasks` tasks of `cpus` workers each, all
/// running at once: jobs balanced over tasks by duration, then each task's
/// jobs longest first on its workers.
pub fn array_makespan(durations: &[f64], tasks: usize, cpus: usize) -> f64 {
    assign(durations, tasks)
        .iter()
        .map(|g| {
            let d: Vec<f64> = g.iter().map(|&k| durations[k]).collect();
            makespan(&d, cpus)
        })
        .fold(0.0, f64::max)
}

/// The durations of jobs that share prefixes (`prefixes[k]`: job k's prefix
/// id and the duration of computing it): the longest job of each prefix
/// computes it (it runs first), every other one starts from it and is
/// shorter by it. What `sweep run` does when the prefix is stored by the
/// time the shorter jobs start, as longest-first ordering makes likely; jobs
/// of one prefix that start at once each compute it.
pub fn with_shared_prefixes(durations: &[f64], prefixes: &[(Option<&str>, f64)]) -> Vec<f64> {
    let mut payer: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for (k, (id, _)) in prefixes.iter().enumerate() {
        if let Some(id) = id {
            let e = payer.entry(id).or_insert(k);
            if durations[k] > durations[*e] {
                *e = k;
            }
        }
    }
    durations
        .iter()
        .zip(prefixes)
        .enumerate()
        .map(|(k, (&d, (id, prefix)))| match id {
            Some(id) if payer[id] != k => (d - prefix).max(0.0),
            _ => d,
        })
        .collect()
}

/// What a plan of jobs costs, in the unit of its durations (seconds, or
/// particle-steps without a calibration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Makespans {
    /// On the pool, longest job first.
    pub pool: f64,
    /// The sum of every job's duration.
    pub total: f64,
    /// As a Slurm array (tasks × CPUs, all running at once), when asked for.
    pub array: Option<f64>,
    /// The longest single job (its index and duration): no pool or array
    /// finishes sooner.
    pub critical: (usize, f64),
}

impl Makespans {
    /// The makespans of jobs of `durations` on `workers` workers, and as an
    /// array of `(tasks, cpus)` if given; None without jobs.
    pub fn of(durations: &[f64], workers: usize, array: Option<(usize, usize)>) -> Option<Self> {
        let critical = durations
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))?;
        Some(Makespans {
            pool: makespan(durations, workers),
            total: durations.iter().sum(),
            array: array.map(|(tasks, cpus)| array_makespan(durations, tasks, cpus)),
            critical,
        })
    }
}

/// The time left of a running campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeLeft {
    /// Seconds until the last job ends, on the pool, longest first.
    pub makespan: f64,
    /// Seconds of the longest remaining job, which no pool can shorten.
    pub longest: f64,
    /// That job, as `[variant] rate seed s`.
    pub longest_job: String,
}

/// The unfinished jobs' remaining work at the speed measured for their
/// variant and rate (else the campaign's), run longest first on `workers`
/// workers. None before anything is measured.
pub fn time_left(rows: &[JobRow], workers: usize) -> Option<TimeLeft> {
    let done_work = |r: &JobRow| {
        if r.status == JobStatus::Done {
            r.cost
        } else {
            r.cost * r.steps as f64 / r.total_steps.max(1) as f64
        }
    };
    let speed = |pick: &dyn Fn(&JobRow) -> bool| {
        let (w, c) = rows
            .iter()
            .filter(|r| pick(r))
            .fold((0.0, 0.0), |(w, c), r| {
                (w + r.wall_seconds, c + done_work(r))
            });
        (w > 0.0 && c > 0.0).then(|| w / c)
    };
    let overall = speed(&|_| true)?;
    let mut left = Vec::new();
    for r in rows
        .iter()
        .filter(|r| matches!(r.status, JobStatus::Pending | JobStatus::Running))
    {
        let per = speed(&|o| o.variant == r.variant && o.rate == r.rate).unwrap_or(overall);
        left.push(((r.cost - done_work(r)) * per, r.label()));
    }
    let (longest, longest_job) = left
        .iter()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .cloned()
        .unwrap_or((0.0, String::new()));
    let durations: Vec<f64> = left.iter().map(|l| l.0).collect();
    Some(TimeLeft {
        makespan: makespan(&durations, workers),
        longest,
        longest_job,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lpt_balances_and_keeps_every_job_once() {
        let costs = [5.0, 1.0, 4.0, 2.0, 3.0, 3.0];
        let groups = assign(&costs, 3);
        let mut all: Vec<usize> = groups.concat();
        all.sort();
        assert_eq!(all, vec![0, 1, 2, 3, 4, 5]);
        let loads: Vec<f64> = groups
            .iter()
            .map(|g| g.iter().map(|&k| costs[k]).sum())
            .collect();
        // 18 over 3 tasks: LPT finds 6, 6, 6.
        assert_eq!(loads, vec![6.0, 6.0, 6.0]);
        assert_eq!(makespan(&costs, 3), 6.0);
        assert_eq!(makespan(&costs, 1), 18.0);
        // The longest job bounds any pool.
        assert_eq!(makespan(&costs, 100), 5.0);
        assert_eq!(array_makespan(&costs, 2, 2), 5.0);
        let m = Makespans::of(&costs, 3, Some((2, 2))).expect("jobs");
        assert_eq!(
            (m.pool, m.total, m.array, m.critical),
            (6.0, 18.0, Some(5.0), (0, 5.0))
        );
        assert_eq!(Makespans::of(&[], 3, None), None);
    }
}
