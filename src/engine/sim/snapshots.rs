//! When a job records particle-level snapshots (issue 17): at the start and
//! the end of each phase, at given densities during the compression, and at
//! log-spaced times of the post-relaxation. A snapshot is an output, not a
//! parameter: asking for one never changes a job's trajectory or its identity.
//!
//! The points are steps of the job, computed from its [`PhasePlan`] with the
//! functions the sampling grids use, so a density's snapshot is the first
//! step whose density reaches it, the same step as its sample.

use serde::{Deserialize, Serialize};

use super::plan::PhasePlan;
use crate::engine::params::ParamError;
use crate::engine::schedule::{self, Phase};

/// The snapshots a job records (`snapshots` in a spec; `sweep simulate
/// --snapshot-…`). Empty by default: no snapshot, no cost.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SnapshotRequest {
    /// The start of the job and the end of each phase.
    pub phase_ends: bool,
    /// Area fractions during the compression (each strictly between the
    /// initial and the target density).
    pub densities: Vec<f64>,
    /// Log-spaced times of the post-relaxation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relaxation: Option<LogTimes>,
}

/// Times `first_ns` · 10^(k / per_decade) after the end of the compression,
/// within the post-relaxation, and its end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogTimes {
    pub first_ns: f64,
    pub per_decade: u32,
}

/// Most snapshots one job may record (each is a whole state, ~100 bytes per
/// particle).
pub const MAX_SNAPSHOTS: usize = 1000;

/// One snapshot point: the job's step and what it marks.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotPoint {
    pub step: u64,
    /// The density (area fraction) after that step.
    pub density: f64,
    /// `start`, `end of compression`, `rho=0.8`, `t=0.1 ns` (several joined
    /// by `; ` when they fall on the same step).
    pub label: String,
}

/// A job's snapshot points and the next one due, for a loop that advances
/// the simulation: how far it may run, and which points the current step
/// reaches.
#[derive(Clone, Debug)]
pub struct SnapshotCursor {
    points: Vec<SnapshotPoint>,
    next: usize,
}

impl SnapshotCursor {
    /// The points after `resumed_at` (those at or before it were recorded
    /// with the state resumed from), or all of them for a fresh start.
    pub fn new(points: Vec<SnapshotPoint>, resumed_at: Option<u64>) -> Self {
        let next = resumed_at.map_or(0, |step| points.partition_point(|p| p.step <= step));
        SnapshotCursor { points, next }
    }

    /// Steps from `step` to the next point (`u64::MAX` when none is left).
    pub fn steps_to_next(&self, step: u64) -> u64 {
        self.points
            .get(self.next)
            .map_or(u64::MAX, |p| p.step - step)
    }

    /// The points at `step`, each returned once.
    pub fn take_due(&mut self, step: u64) -> &[SnapshotPoint] {
        let start = self.next;
        while self.points.get(self.next).is_some_and(|p| p.step == step) {
            self.next += 1;
        }
        &self.points[start..self.next]
    }

    /// The points already taken.
    pub fn taken(&self) -> &[SnapshotPoint] {
        &self.points[..self.next]
    }
}

impl SnapshotRequest {
    pub fn is_empty(&self) -> bool {
        !self.phase_ends && self.densities.is_empty() && self.relaxation.is_none()
    }

    /// Check the request against the protocol's densities; errors name the
    /// field under `prefix`.
    pub fn validate(&self, prefix: &str, initial: f64, target: f64) -> Result<(), ParamError> {
        for (k, &rho) in self.densities.iter().enumerate() {
            if !(rho > initial && rho < target) {
                return Err(ParamError {
                    path: format!("{prefix}.densities[{k}]"),
                    expected: format!(
                        "a density strictly between the initial density {initial} and the target {target}"
                    ),
                    found: format!("{rho}"),
                });
            }
        }
        if let Some(r) = &self.relaxation {
            if !(r.first_ns.is_finite() && r.first_ns > 0.0) {
                return Err(ParamError {
                    path: format!("{prefix}.relaxation.first_ns"),
                    expected: "a positive time in ns".into(),
                    found: format!("{}", r.first_ns),
                });
            }
            if !(1..=100).contains(&r.per_decade) {
                return Err(ParamError {
                    path: format!("{prefix}.relaxation.per_decade"),
                    expected: "a whole number of points per decade in [1, 100]".into(),
                    found: format!("{}", r.per_decade),
                });
            }
        }
        Ok(())
    }

    /// The job's snapshot points, in step order, one per step.
    pub fn points(&self, plan: &PhasePlan, particles: usize, dt_ns: f64) -> Vec<SnapshotPoint> {
        let mut points: Vec<(u64, String)> = Vec::new();
        let pre = plan.steps(Phase::PreRelax);
        let comp = plan.steps(Phase::Compression);
        let post_start = pre + comp;
        if self.phase_ends {
            points.push((0, "start".into()));
            if pre > 0 {
                points.push((pre, "end of pre_relax".into()));
            }
            points.push((post_start, "end of compression".into()));
            if plan.steps(Phase::PostRelax) > 0 {
                points.push((plan.total_steps(), "end of post_relax".into()));
            }
        }
        for &rho in &self.densities {
            let n = schedule::first_step_at_density(&plan.compression, particles, rho);
            points.push((pre + n, format!("rho={rho}")));
        }
        if let Some(r) = &self.relaxation {
            // The times asked for name the points; each falls on the nearest
            // step (as the sampling's logarithmic grid rounds them).
            let post = plan.steps(Phase::PostRelax);
            for k in 0.. {
                let t = r.first_ns * 10f64.powf(k as f64 / r.per_decade as f64);
                let n = (t / dt_ns).round().max(1.0) as u64;
                if n >= post {
                    break;
                }
                points.push((post_start + n, format!("t={} ns", round_ns(t))));
            }
            if post > 0 {
                let t = round_ns(post as f64 * dt_ns);
                points.push((post_start + post, format!("t={t} ns")));
            }
        }
        points.sort_by_key(|p| p.0);
        let density = |step: u64| {
            let n = step.saturating_sub(pre).min(comp);
            schedule::density_of(particles, plan.compression.side_after(n))
        };
        let mut out: Vec<SnapshotPoint> = Vec::new();
        for (step, label) in points {
            match out.last_mut() {
                Some(last) if last.step == step => {
                    if !last.label.split("; ").any(|l| l == label) {
                        last.label.push_str("; ");
                        last.label.push_str(&label);
                    }
                }
                _ => out.push(SnapshotPoint {
                    step,
                    density: density(step),
                    label,
                }),
            }
        }
        out.truncate(MAX_SNAPSHOTS);
        out
    }
}

/// A time in ns to four significant digits, for a label.
fn round_ns(t: f64) -> f64 {
    if t <= 0.0 {
        return 0.0;
    }
    let scale = 10f64.powi(3 - t.log10().floor() as i32);
    (t * scale).round() / scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::params::JobParams;

    fn plan() -> (PhasePlan, JobParams) {
        let mut p = JobParams::study(1e-4, 1);
        p.particles = 100;
        p.protocol.pre_relax_ns = 0.1;
        p.protocol.post_relax_ns = 1.0;
        (
            PhasePlan::of(&crate::engine::ValidParams::new(p.clone()).unwrap()).unwrap(),
            p,
        )
    }

    #[test]
    fn no_request_no_points() {
        let (plan, p) = plan();
        assert!(SnapshotRequest::default()
            .points(&plan, p.particles, 0.03)
            .is_empty());
    }

    #[test]
    fn phase_ends_densities_and_times_fall_on_their_steps() {
        let (plan, p) = plan();
        let dt_ns = 0.0296;
        let r = SnapshotRequest {
            phase_ends: true,
            densities: vec![0.8, 0.6],
            relaxation: Some(LogTimes {
                first_ns: 0.1,
                per_decade: 1,
            }),
        };
        let pts = r.points(&plan, p.particles, dt_ns);
        let pre = plan.pre_relax_steps;
        let comp = plan.compression.steps;
        assert_eq!(pts[0].step, 0);
        assert_eq!(pts[0].label, "start");
        assert!(pts.windows(2).all(|w| w[0].step < w[1].step));
        let density_at = |label: &str| {
            let pt = pts.iter().find(|q| q.label == label).unwrap();
            let n = pt.step - pre;
            (
                schedule::density_of(p.particles, plan.compression.side_after(n - 1)),
                schedule::density_of(p.particles, plan.compression.side_after(n)),
            )
        };
        for (label, rho) in [("rho=0.6", 0.6), ("rho=0.8", 0.8)] {
            let (before, at) = density_at(label);
            assert!(before < rho && at >= rho, "{label}: {before} {at}");
            let pt = pts.iter().find(|q| q.label == label).unwrap();
            assert_eq!(pt.density, at);
        }
        assert_eq!(
            pts[0].density,
            schedule::density_of(p.particles, plan.compression.initial_side)
        );
        let last = pts.last().unwrap();
        assert_eq!(last.step, plan.total_steps());
        // The end of the post-relaxation is also the log grid's last point.
        assert!(last.label.contains("end of post_relax") && last.label.contains("t="));
        let t01 = pts.iter().find(|q| q.label == "t=0.1 ns").unwrap();
        assert_eq!(t01.step, pre + comp + (0.1f64 / dt_ns).round() as u64);
    }

    #[test]
    fn densities_outside_the_compression_are_refused_by_path() {
        let r = SnapshotRequest {
            densities: vec![0.7, 0.97],
            ..Default::default()
        };
        let e = r.validate("snapshots", 0.5, 0.95).unwrap_err();
        assert_eq!(e.path, "snapshots.densities[1]");
    }
}
