//! Reporters of campaign events: progress bars on a terminal, log lines
//! otherwise (one per finished job and checkpoint, and a periodic summary).

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::log::CampaignLog;
use super::{job_label, Event};
use crate::sweep::{Campaign, Job};

/// A line to stderr that never fails: a closed pipe loses the log line, and
/// the campaign goes on (the campaign's log file keeps it).
macro_rules! log_line {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

/// Human-readable duration: `1h02m`, `3m05s`, `12.3s`.
pub fn human_duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "?".into();
    }
    let s = seconds.max(0.0);
    if s < 60.0 {
        format!("{s:.1}s")
    } else if s < 3600.0 {
        format!("{}m{:02}s", (s / 60.0) as u64, (s % 60.0) as u64)
    } else {
        format!(
            "{}h{:02}m",
            (s / 3600.0) as u64,
            ((s % 3600.0) / 60.0) as u64
        )
    }
}

/// Consumes events and shows them: bars on a terminal, lines elsewhere.
pub struct Reporter {
    name: String,
    /// The campaign's log file: every line shown, and the checkpoints and
    /// summaries a terminal does not show.
    log: Option<CampaignLog>,
    /// The campaign's jobs, as the events index them (adaptive batches appended).
    jobs: Vec<Job>,
    bars: Option<Bars>,
    started: Instant,
    last_summary: Instant,
    summary_every: Duration,
    total_cost: f64,
    done_cost: f64,
    /// Progress (in particle-steps) of each running job.
    running: BTreeMap<usize, f64>,
    finished: usize,
    failed: usize,
    to_run: usize,
    /// Work done when this run started (for its speed).
    start_work: f64,
}

struct Bars {
    multi: MultiProgress,
    campaign: ProgressBar,
    jobs: BTreeMap<usize, ProgressBar>,
}

/// Work is counted in units of 1e6 particle-steps on the bars.
const UNIT: f64 = 1e6;

impl Reporter {
    /// `terminal`: draw bars (else print log lines to stderr).
    pub fn new(campaign: &Campaign, terminal: bool, log: Option<CampaignLog>) -> Self {
        let total_cost = campaign.cost();
        let bars = terminal.then(|| {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let bar = multi.add(ProgressBar::new((total_cost / UNIT).ceil() as u64));
            bar.set_style(
                ProgressStyle::with_template(
                    "{prefix} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta_precise} {msg}",
                )
                .expect("template")
                .progress_chars("=> "),
            );
            bar.set_prefix(campaign.spec.name.clone());
            Bars {
                multi,
                campaign: bar,
                jobs: BTreeMap::new(),
            }
        });
        Reporter {
            name: campaign.spec.name.clone(),
            log,
            jobs: campaign.jobs.clone(),
            bars,
            started: Instant::now(),
            last_summary: Instant::now(),
            summary_every: Duration::from_secs(30),
            total_cost,
            done_cost: 0.0,
            running: BTreeMap::new(),
            finished: 0,
            failed: 0,
            to_run: 0,
            start_work: 0.0,
        }
    }

    fn label(&self, index: usize) -> String {
        job_label(&self.jobs[index])
    }

    fn work_done(&self) -> f64 {
        self.done_cost + self.running.values().sum::<f64>()
    }

    /// Show a line (above the bars, or on stderr) and log it.
    fn line(&self, text: String) {
        self.record(&text);
        match &self.bars {
            Some(b) => {
                let _ = b.multi.println(text);
            }
            None => log_line!("{text}"),
        }
    }

    /// Log a line without showing it.
    fn record(&self, text: &str) {
        if let Some(log) = &self.log {
            log.line(text);
        }
    }

    /// A line that only plain output shows (bars show it otherwise); always logged.
    fn detail(&self, text: String) {
        self.record(&text);
        if self.bars.is_none() {
            log_line!("{text}");
        }
    }

    pub fn handle(&mut self, ev: &Event) {
        match ev {
            Event::CampaignStarted {
                jobs,
                to_run,
                already_done,
                skipped_failed,
                workers,
                done_cost,
                partial_cost,
            } => {
                self.done_cost = *done_cost + *partial_cost;
                self.start_work = self.done_cost;
                self.to_run = *to_run;
                let mut text = format!(
                    "{}: {jobs} jobs, {already_done} already done, {to_run} to run on {workers} worker(s)",
                    self.name
                );
                if *skipped_failed > 0 {
                    text.push_str(&format!(
                        ", {skipped_failed} failed skipped (--retry-failed runs them)"
                    ));
                }
                self.line(text);
                if let Some(b) = &self.bars {
                    b.campaign.set_position((self.done_cost / UNIT) as u64);
                    b.campaign.reset_eta();
                }
            }
            Event::JobsAdded { jobs, reason } => self.jobs_added(jobs, reason),
            Event::JobStarted {
                index,
                resumed_at,
                from_prefix,
                warning,
            } => {
                if let Some(w) = warning {
                    self.line(format!("warning: {}: {w}", self.label(*index)));
                }
                self.job_started(*index, *resumed_at, *from_prefix)
            }
            Event::JobProgress {
                index,
                step,
                total_steps,
                phase,
                density,
                pressure_mpa,
                steps_per_second,
            } => {
                let j = &self.jobs[*index];
                self.running
                    .insert(*index, j.cost * *step as f64 / (*total_steps).max(1) as f64);
                let work = self.work_done();
                if let Some(b) = &self.bars {
                    if let Some(bar) = b.jobs.get(index) {
                        bar.set_message(format!(
                            "{phase:<11} ρ={density:.4} p={pressure_mpa:>9.2} MPa {:>7.0} steps/s {:>5.1}%",
                            steps_per_second,
                            100.0 * *step as f64 / (*total_steps).max(1) as f64
                        ));
                    }
                    b.campaign.set_position((work / UNIT) as u64);
                }
                self.maybe_summary();
            }
            Event::JobCheckpointed { index, step } => {
                self.detail(format!("checkpoint {} at step {step}", self.label(*index)));
            }
            Event::JobFinished {
                index,
                wall_seconds,
                steps,
            } => self.job_finished(*index, *wall_seconds, *steps),
            Event::JobFailed { index, error } => {
                self.running.remove(index);
                self.failed += 1;
                self.remove_bar(*index);
                self.line(format!("FAILED {}: {error}", self.label(*index)));
            }
            Event::JobInterrupted { index, step } => {
                self.running.remove(index);
                self.remove_bar(*index);
                self.line(format!(
                    "checkpointed {} at step {step} (interrupted)",
                    self.label(*index)
                ));
            }
            Event::StoreFailed { message } => {
                self.line(format!("database error, stopping: {message}"));
            }
            Event::CampaignFinished => {
                if let Some(b) = &self.bars {
                    b.campaign.finish_and_clear();
                }
            }
        }
    }

    /// An adaptive rule added jobs: they count into the total and the bar.
    fn jobs_added(&mut self, jobs: &[Job], reason: &str) {
        let cost: f64 = jobs.iter().map(|j| j.cost).sum();
        self.total_cost += cost;
        self.to_run += jobs.len();
        self.jobs.extend(jobs.iter().cloned());
        if let Some(b) = &self.bars {
            b.campaign
                .set_length((self.total_cost / UNIT).ceil() as u64);
        }
        self.line(format!("{reason} ({} job(s) added)", jobs.len()));
    }

    /// A job started (or resumed at a step): its own bar, its work so far
    /// moved from done to running.
    fn job_started(&mut self, index: usize, resumed_at: Option<u64>, from_prefix: bool) {
        let j = &self.jobs[index];
        let frac = resumed_at.map_or(0.0, |s| s as f64 / j.total_steps.max(1) as f64);
        self.done_cost -= frac * j.cost;
        self.running.insert(index, frac * j.cost);
        if let Some(b) = &mut self.bars {
            let bar = b.multi.add(ProgressBar::new_spinner());
            bar.set_style(ProgressStyle::with_template("  {prefix:>14} {msg}").expect("template"));
            bar.set_prefix(job_label(j));
            bar.set_message(match (resumed_at, from_prefix) {
                (Some(s), true) => format!("from the shared prefix at step {s}"),
                (Some(s), false) => format!("resumed at step {s}"),
                (None, _) => "starting".into(),
            });
            b.jobs.insert(index, bar);
        }
        match (resumed_at, from_prefix) {
            (Some(step), true) => self.record(&format!(
                "start {} from its seed's shared prefix (step {step})",
                self.label(index)
            )),
            (Some(step), false) => {
                self.detail(format!("resume {} at step {step}", self.label(index)))
            }
            (None, _) => self.record(&format!("start {}", self.label(index))),
        }
    }

    fn job_finished(&mut self, index: usize, wall_seconds: f64, steps: u64) {
        let j = &self.jobs[index];
        self.running.remove(&index);
        self.done_cost += j.cost;
        self.finished += 1;
        self.remove_bar(index);
        self.line(format!(
            "done {} ({} steps) in {} [{}/{}]",
            self.label(index),
            steps,
            human_duration(wall_seconds),
            self.finished + self.failed,
            self.to_run
        ));
    }

    fn remove_bar(&mut self, index: usize) {
        if let Some(b) = &mut self.bars {
            if let Some(bar) = b.jobs.remove(&index) {
                bar.finish_and_clear();
                b.multi.remove(&bar);
            }
        }
    }

    /// A summary every 30 s: on stderr without bars, in the log always.
    /// The ETA runs the work left at this run's speed on the workers, and is
    /// never shorter than the longest running job's remainder at one worker's
    /// speed.
    fn maybe_summary(&mut self) {
        if self.last_summary.elapsed() < self.summary_every {
            return;
        }
        self.last_summary = Instant::now();
        let work = self.work_done();
        let elapsed = self.started.elapsed().as_secs_f64();
        let fraction = work / self.total_cost.max(1.0);
        let done_here = (work - self.start_work).max(0.0);
        let eta = if done_here > 0.0 && elapsed > 0.0 {
            let speed = done_here / elapsed;
            let per_worker = speed / self.running.len().max(1) as f64;
            let longest = self
                .running
                .iter()
                .map(|(k, done)| self.jobs[*k].cost - done)
                .fold(0.0, f64::max);
            human_duration(((self.total_cost - work) / speed).max(longest / per_worker))
        } else {
            "unknown".into()
        };
        let text = format!(
            "progress: {}/{} jobs finished, {} running, {} failed, work {:.1}%, elapsed {}, ETA {eta}",
            self.finished,
            self.to_run,
            self.running.len(),
            self.failed,
            100.0 * fraction,
            human_duration(elapsed)
        );
        self.detail(text);
    }
}
