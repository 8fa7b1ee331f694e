//! Section 2: per variant and rate, the jobs done, running, pending and
//! failed (with their messages), and what they cost.

use super::format::{duration, num};
use super::html::{Cell, Html};
use super::{Page, SECTIONS};
use crate::analysis::data::variant_name;
use crate::store::JobRow;
use crate::store::JobStatus;

/// Counts and costs of a group of jobs.
#[derive(Default)]
struct Tally {
    jobs: usize,
    done: usize,
    running: usize,
    pending: usize,
    failed: usize,
    wall_seconds: f64,
    cpu_seconds: f64,
    particle_steps_done: f64,
    particle_steps_total: f64,
}

impl Tally {
    fn of<'a>(jobs: impl Iterator<Item = &'a JobRow>) -> Tally {
        let mut t = Tally::default();
        for j in jobs {
            t.jobs += 1;
            match j.status {
                JobStatus::Done => t.done += 1,
                JobStatus::Running => t.running += 1,
                JobStatus::Pending => t.pending += 1,
                JobStatus::Failed => t.failed += 1,
            }
            t.wall_seconds += j.wall_seconds;
            t.cpu_seconds += j.cpu_seconds;
            t.particle_steps_done += j.particle_steps_done();
            t.particle_steps_total += j.particle_steps_total();
        }
        t
    }

    fn cells(&self, variant: &str, rate: &str) -> Vec<Cell> {
        let count = |n: usize| Cell::number(n.to_string(), n as f64);
        let mut failed = count(self.failed);
        if self.failed > 0 {
            failed = failed.with_class("num failed");
        }
        vec![
            Cell::text(variant),
            Cell::text(rate),
            count(self.jobs),
            count(self.done),
            count(self.running),
            count(self.pending),
            failed,
            Cell::number(duration(self.wall_seconds), self.wall_seconds),
            Cell::number(duration(self.cpu_seconds), self.cpu_seconds),
            Cell::number(num(self.particle_steps_done), self.particle_steps_done),
            Cell::number(num(self.particle_steps_total), self.particle_steps_total),
        ]
    }
}

pub fn section(h: &mut Html, page: &Page) {
    let (id, title) = SECTIONS[1];
    h.section(id, title, |h| {
        if page.jobs.is_empty() {
            h.not_applicable("The campaign has no job registered.");
            return;
        }
        let mut rows = Vec::new();
        for v in &page.variant_labels {
            for r in &page.rate_names {
                let t = Tally::of(page.jobs.iter().filter(|j| &j.variant == v && &j.rate == r));
                if t.jobs > 0 {
                    rows.push(t.cells(&variant_name(v), r));
                }
            }
        }
        rows.push(Tally::of(page.jobs.iter()).cells("all", "all"));
        h.paragraph(
            "Wall and CPU time are summed over the jobs' attempts and resumes (CPU: the worker thread's); \
             particle-steps are the steps done (at the last checkpoint) times N, against the jobs' totals.",
        );
        h.table(
            "progress",
            "Jobs per variant and rate",
            &["variant", "rate", "jobs", "done", "running", "pending", "failed", "wall", "CPU", "particle-steps done", "of"],
            rows,
        );
        failures(h, page);
    });
}

fn failures(h: &mut Html, page: &Page) {
    let failed: Vec<&JobRow> = page
        .jobs
        .iter()
        .filter(|j| j.status == JobStatus::Failed)
        .collect();
    if failed.is_empty() {
        h.not_applicable("No job failed.");
        return;
    }
    let rows = failed
        .iter()
        .map(|j| {
            vec![
                Cell::text(variant_name(&j.variant)),
                Cell::text(&j.rate),
                Cell::number(j.seed.to_string(), j.seed as f64),
                Cell::number(j.attempts.to_string(), f64::from(j.attempts)),
                Cell::text(j.id.chars().take(12).collect::<String>()),
                Cell::text(j.error.as_deref().unwrap_or("(no message)")),
            ]
        })
        .collect();
    h.table(
        "failures",
        &format!("Failed jobs ({}), with their messages", failed.len()),
        &["variant", "rate", "seed", "attempts", "job", "message"],
        rows,
    );
}
