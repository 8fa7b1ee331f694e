//! Adaptive ensembles: a rate whose seeds are a target (`"seeds": {"until_sem_mpa":
//! 10, "observable": "p_0.95", "min": 4, "max": 100}`) runs seeds 1, 2, 3, …
//! in batches until the standard error of the observable over its finished
//! seeds falls under the target, or `max` seeds have run.
//!
//! The rule is evaluated only when every job of the seeds so far has ended
//! (done or failed), and it reads only their stored results. So the seeds a
//! campaign ends with are a function of the spec alone: the same whatever the
//! pool size, the order in which jobs finished, or how often the campaign was
//! interrupted. `run` replays the rule from the database when it starts, and
//! `status` shows where each adaptive rate stands.
//!
//! Stopping when SE < target biases the reported SE slightly low; the rule's
//! minimum and its batches (`../shared/NUMERICS.md`) limit that, and the rule
//! is printed beside the result.

use crate::analysis::observables::Observable;
use crate::analysis::stats;
use crate::store::{JobStatus, Store, StoreError};
use crate::sweep::{AdaptiveSeeds, Campaign, Job, SpecError};

/// One adaptive (variant, rate) of a campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    pub variant: usize,
    pub rate: usize,
    pub rule: AdaptiveSeeds,
    pub observable: Observable,
}

/// Where an adaptive group stands.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Jobs of the seeds so far are still to end.
    Waiting,
    /// The standard error is at or under the target.
    Reached,
    /// `max` seeds have run without reaching the target.
    AtMax,
    /// The target is missed: run seeds up to this count.
    More(u64),
}

/// The state of a group after its stored results.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Seeds registered so far (1..=seeds).
    pub seeds: u64,
    /// Of them, jobs that have ended (done or failed).
    pub ended: u64,
    /// Finished jobs with a value of the observable.
    pub values: usize,
    pub mean: f64,
    pub sem: f64,
    pub decision: Decision,
}

/// The adaptive groups of a campaign, variant-major.
pub fn groups(campaign: &Campaign) -> Vec<Group> {
    let mut out = Vec::new();
    for v in 0..campaign.variants.len() {
        for (k, rate) in campaign.spec.rates.iter().enumerate() {
            if let Some(rule) = rate.seeds.adaptive() {
                out.push(Group {
                    variant: v,
                    rate: k,
                    rule: rule.clone(),
                    observable: Observable::parse(&rule.observable).expect("validated"),
                });
            }
        }
    }
    out
}

impl Group {
    /// Whether a job of this variant label and rate name belongs to this group.
    pub fn holds_job(&self, campaign: &Campaign, variant: &str, rate: &str) -> bool {
        variant == campaign.variants[self.variant].label
            && rate == campaign.spec.rates[self.rate].name
    }

    /// Whether `job` belongs to this group.
    pub fn holds(&self, campaign: &Campaign, job: &Job) -> bool {
        self.holds_job(campaign, &job.variant, &job.rate)
    }

    /// Evaluate the rule on the group's stored results; `jobs` are the
    /// campaign's jobs so far (the group's are seeds 1..=n of them).
    pub fn evaluate(
        &self,
        store: &Store,
        campaign: &Campaign,
        jobs: &[Job],
    ) -> Result<Evaluation, StoreError> {
        let members: Vec<(String, u64)> = jobs
            .iter()
            .filter(|j| self.holds(campaign, j))
            .map(|j| (j.id.clone(), j.seed))
            .collect();
        self.evaluate_members(store, campaign, &members)
    }

    /// [`Group::evaluate`] on the group's jobs given as (id, seed).
    pub fn evaluate_members(
        &self,
        store: &Store,
        campaign: &Campaign,
        members: &[(String, u64)],
    ) -> Result<Evaluation, StoreError> {
        let target_density = campaign.variants[self.variant]
            .scene
            .protocol
            .target_density;
        let mut ended = 0;
        let mut values = Vec::new();
        for (id, seed) in members {
            match store.job_status(id)? {
                Some(JobStatus::Done) => {
                    ended += 1;
                    let curves = store.job_curves(id, *seed)?;
                    if let Some(x) = self.observable.of_job(&curves, target_density) {
                        values.push(x);
                    }
                }
                Some(JobStatus::Failed) => ended += 1,
                _ => {}
            }
        }
        let seeds = members.len() as u64;
        let (mean, _, sem, _) = stats::summary(&values);
        let decision = if ended < seeds {
            Decision::Waiting
        } else if values.len() >= 2 && sem <= self.rule.until_sem_mpa {
            Decision::Reached
        } else if seeds >= self.rule.max {
            Decision::AtMax
        } else {
            Decision::More(self.rule.next_count(seeds))
        };
        Ok(Evaluation {
            seeds,
            ended,
            values: values.len(),
            mean,
            sem,
            decision,
        })
    }

    /// The jobs of seeds `from..=to` of this group.
    pub fn jobs(&self, campaign: &Campaign, from: u64, to: u64) -> Result<Vec<Job>, SpecError> {
        let seeds: Vec<u64> = (from..=to).collect();
        campaign.jobs_for(self.variant, self.rate, &seeds)
    }

    /// One line for `status` and the run's log.
    pub fn describe(&self, campaign: &Campaign, e: &Evaluation) -> String {
        let rate = &campaign.spec.rates[self.rate].name;
        let variant = &campaign.variants[self.variant].label;
        let head = if variant.is_empty() {
            rate.clone()
        } else {
            format!("{variant} {rate}")
        };
        let unit = self.observable.unit();
        let sem = if e.values >= 2 {
            format!(
                "SE of {} = {:.3} {unit} over {} seeds",
                self.observable.name(),
                e.sem,
                e.values
            )
        } else {
            format!("SE of {} not known yet", self.observable.name())
        };
        let target = format!("target {} {unit}", self.rule.until_sem_mpa);
        let tail = match &e.decision {
            Decision::Waiting => format!("{} of {} seeds ended; {sem}; {target}", e.ended, e.seeds),
            Decision::Reached => format!("target reached at {} seeds: {sem} <= {target}", e.seeds),
            Decision::AtMax => format!(
                "stopped at max = {} seeds without reaching it: {sem} > {target}",
                self.rule.max
            ),
            Decision::More(n) => format!("{sem} > {target}: adding seeds {}..{n}", e.seeds + 1),
        };
        format!(
            "{head}: adaptive seeds (min {}, batch {}, max {}): {tail}",
            self.rule.min,
            self.rule.batch(),
            self.rule.max
        )
    }
}

/// Replay every group's rule on the stored results, adding (and registering)
/// the batches it decides, until every group waits or has settled. Returns
/// the jobs added, in order.
pub fn catch_up(
    store: &mut Store,
    campaign_id: i64,
    campaign: &Campaign,
    jobs: &mut Vec<Job>,
) -> Result<Vec<Job>, super::RunError> {
    let groups = groups(campaign);
    let mut added = Vec::new();
    loop {
        let mut more = Vec::new();
        for g in &groups {
            let e = g.evaluate(store, campaign, jobs)?;
            if let Decision::More(n) = e.decision {
                more.extend(g.jobs(campaign, e.seeds + 1, n)?);
            }
        }
        if more.is_empty() {
            return Ok(added);
        }
        store.add_jobs(campaign_id, &more)?;
        jobs.extend(more.iter().cloned());
        added.extend(more);
    }
}
