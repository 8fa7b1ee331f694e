//! `sweep simulate`: one job end to end, with progress and a summary.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::engine::params::{study_rate, JobParams, STUDY_RATES};
use crate::engine::sim::{LogTimes, SnapshotCursor, SnapshotPoint, SnapshotRequest};
use crate::engine::{Phase, Sample, Simulation, ValidParams};
use crate::snapshot::Snapshot;

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Named strain rate of the study: v1 (ε = 1e-5 per step) … v5 (1e-9).
    #[arg(long, conflicts_with = "strain_per_step")]
    pub rate: Option<String>,
    /// Relative shrink of the cell side per step, ε (instead of --rate).
    #[arg(long, allow_hyphen_values = true)]
    pub strain_per_step: Option<f64>,
    /// Seed of the initial structure.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = super::seed_number)]
    pub seed: u64,
    /// Number of particles N (default 1000, or the --init file's).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub particles: Option<usize>,
    /// Start from the structure in this file (a LAMMPS data file with
    /// atom_style sphere, or a CSV with the cell side, as `sweep structure`
    /// writes them) instead of growing one; its cell sets the initial density.
    #[arg(long, value_name = "FILE", conflicts_with = "initial_structure")]
    pub init: Option<PathBuf>,
    /// Time step as a multiple of T (0.04 T ≈ 29.6 fs).
    #[arg(long, allow_hyphen_values = true)]
    pub dt_factor: Option<f64>,
    /// Duration of the preliminary relaxation, ns.
    #[arg(long, allow_hyphen_values = true)]
    pub pre_relax_ns: Option<f64>,
    /// Duration of the post-compression relaxation, ns.
    #[arg(long, allow_hyphen_values = true)]
    pub post_relax_ns: Option<f64>,
    /// Target density of the compression.
    #[arg(long, allow_hyphen_values = true)]
    pub target_density: Option<f64>,
    /// Verlet-list skin in units of d (a speed knob; 0.05 by default).
    #[arg(long, allow_hyphen_values = true)]
    pub skin_d: Option<f64>,
    /// Large-strain correction c_H of the Hertz law (0: plain Hertz).
    #[arg(long, allow_hyphen_values = true)]
    pub c_h: Option<f64>,
    /// Generator of the initial structure.
    #[arg(long, value_enum, default_value_t = super::Generator::Tree)]
    pub initial_structure: super::Generator,
    /// Switch off the elastic (modified Hertz) repulsion.
    #[arg(long)]
    pub no_elastic: bool,
    /// Switch off the viscous contact stresses.
    #[arg(long)]
    pub no_viscous: bool,
    /// Switch off the tangential (Mindlin) force.
    #[arg(long)]
    pub no_friction: bool,
    /// Switch off the van der Waals (Hamaker) attraction.
    #[arg(long)]
    pub no_hamaker: bool,
    /// Switch off the interparticle bonds.
    #[arg(long)]
    pub no_bonds: bool,
    /// Set any parameter by its path in the job's JSON, as a spec names it
    /// (e.g. `--set model.material.friction_coefficient=2`); the value is
    /// JSON (a number, true/false, a "string"). Repeatable; applied after the
    /// options above.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Write the trajectory (one row per sample) to this CSV file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Checkpoint the job to this file (every minute and at each phase end)
    /// and, when the file exists, resume from it: an interrupted job goes on
    /// bit-identically, and its trajectory file is the same.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Write particle-level snapshots into this folder, one file per
    /// snapshot (`step-<step>.<format>`) and `index.csv` (step, phase,
    /// label, density, time); by default at the start and the end of each
    /// phase.
    #[arg(long, value_name = "DIR")]
    pub snapshots: Option<PathBuf>,
    /// Snapshots at the start and the end of each phase (the default when no
    /// other --snapshot-… option is given).
    #[arg(long, requires = "snapshots")]
    pub snapshot_phase_ends: bool,
    /// Snapshots at these densities of the compression (comma-separated).
    #[arg(
        long,
        requires = "snapshots",
        value_delimiter = ',',
        value_name = "RHO,…"
    )]
    pub snapshot_densities: Vec<f64>,
    /// Snapshots at log-spaced times of the post-relaxation: the first time in
    /// ns and the points per decade, e.g. `0.01,2`.
    #[arg(long, requires = "snapshots", value_name = "FIRST_NS,PER_DECADE")]
    pub snapshot_relaxation: Option<String>,
    /// Format of the snapshot files.
    #[arg(long, value_enum, default_value_t = super::snapshot::SnapshotFormat::Xyz)]
    pub snapshot_format: super::snapshot::SnapshotFormat,
}

impl SimulateArgs {
    /// The snapshots asked for (empty without --snapshots), validated.
    pub fn snapshot_request(&self, job: &JobParams) -> anyhow::Result<SnapshotRequest> {
        if self.snapshots.is_none() {
            return Ok(SnapshotRequest::default());
        }
        let relaxation = match &self.snapshot_relaxation {
            None => None,
            Some(text) => {
                let parsed = text.split_once(',').and_then(|(a, b)| {
                    Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<u32>().ok()?))
                });
                let Some((first_ns, per_decade)) = parsed else {
                    bail!(
                        "--snapshot-relaxation: expected FIRST_NS,PER_DECADE (e.g. 0.01,2), got {text:?}"
                    );
                };
                Some(LogTimes {
                    first_ns,
                    per_decade,
                })
            }
        };
        let mut request = SnapshotRequest {
            phase_ends: self.snapshot_phase_ends,
            densities: self.snapshot_densities.clone(),
            relaxation,
        };
        if request.is_empty() {
            request.phase_ends = true;
        }
        let p = &job.protocol;
        request
            .validate("--snapshot", p.initial_density, p.target_density)
            .map_err(|e| {
                let option = match e.path.split('.').nth(1) {
                    Some(field) if field.starts_with("densities") => "--snapshot-densities",
                    _ => "--snapshot-relaxation",
                };
                anyhow::anyhow!("{option}: must be {}, got {}", e.expected, e.found)
            })?;
        Ok(request)
    }
    /// The job the arguments describe, validated (the one validation of a
    /// `simulate` job).
    pub fn job(&self) -> anyhow::Result<ValidParams> {
        let strain = match (&self.rate, self.strain_per_step) {
            (Some(name), None) => study_rate(name).with_context(|| {
                let names: Vec<&str> = STUDY_RATES.iter().map(|(n, _)| *n).collect();
                format!("--rate: expected one of {}, got {name:?}", names.join(", "))
            })?,
            (None, Some(e)) => e,
            (None, None) => bail!("give --rate v1..v5 or --strain-per-step"),
            (Some(_), Some(_)) => unreachable!("clap rejects both"),
        };
        let mut job = JobParams::study(strain, self.seed);
        job.particles = self.particles.unwrap_or(1000);
        let p = &mut job.protocol;
        if let Some(v) = self.dt_factor {
            p.dt_factor = v;
        }
        if let Some(v) = self.pre_relax_ns {
            p.pre_relax_ns = v;
        }
        if let Some(v) = self.post_relax_ns {
            p.post_relax_ns = v;
        }
        if let Some(v) = self.target_density {
            p.target_density = v;
        }
        if let Some(v) = self.skin_d {
            p.skin_d = v;
        }
        p.initial_structure = self.initial_structure.into();
        let laws = &mut job.model.laws;
        if let Some(v) = self.c_h {
            laws.elastic.c_h = v;
        }
        laws.elastic.enabled &= !self.no_elastic;
        laws.viscous.enabled &= !self.no_viscous;
        laws.friction.enabled &= !self.no_friction;
        laws.hamaker.enabled &= !self.no_hamaker;
        laws.bonds.enabled &= !self.no_bonds;
        let mut job = self
            .set
            .iter()
            .try_fold(job, |job, s| set_parameter(job, s))?;
        if let Some(path) = &self.init {
            let loaded = crate::structure_io::read(path, &job, self.particles)
                .map_err(|e| anyhow::anyhow!("--init {e}"))?;
            if loaded.overlapping_pairs > 0 {
                errln!(
                    "{}: {} overlapping pair(s), the deepest by {:.2e} d (the limit is {} d)",
                    path.display(),
                    loaded.overlapping_pairs,
                    loaded.max_overlap_d,
                    crate::structure_io::MAX_INITIAL_OVERLAP_D
                );
            }
            crate::structure_io::attach(&mut job, path.display().to_string(), &loaded);
        }
        let valid = ValidParams::new(job).map_err(|e| anyhow::anyhow!("{e}"))?;
        if let Some(why) = crate::engine::dashpots::warning(&valid.model, &valid.protocol) {
            errln!("warning: {why}");
        }
        Ok(valid)
    }
}

/// `--set PATH=VALUE`: the job with the leaf at PATH replaced by VALUE (JSON,
/// else a string), through the setter the spec's axes use.
fn set_parameter(job: JobParams, setting: &str) -> anyhow::Result<JobParams> {
    let Some((path, text)) = setting.split_once('=') else {
        bail!("--set {setting:?}: expected PATH=VALUE, e.g. model.material.friction_coefficient=2");
    };
    let value: serde_json::Value =
        serde_json::from_str(text).unwrap_or_else(|_| serde_json::Value::String(text.to_string()));
    let mut tree = serde_json::to_value(&job)?;
    crate::sweep::path::set_leaf(&mut tree, path, value)
        .map_err(|e| anyhow::anyhow!("--set {setting}: {e}"))?;
    serde_json::from_value(tree)
        .with_context(|| format!("--set {setting}: not a valid value for {path}"))
}

/// What `--checkpoint FILE` holds: the job, its state, and what the summary
/// and the trajectory need, so that a resumed job ends exactly as an
/// uninterrupted one would.
#[derive(serde::Serialize, serde::Deserialize)]
struct SimulateCheckpoint {
    params_json: String,
    state: Vec<u8>,
    samples: Vec<Sample>,
    end_pressure: Vec<(Phase, f64)>,
    wall_seconds: f64,
}

const CHECKPOINT_EVERY: std::time::Duration = std::time::Duration::from_secs(60);

fn read_checkpoint(
    path: &Path,
    job: &ValidParams,
) -> anyhow::Result<Option<(Simulation, SimulateCheckpoint)>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(anyhow::anyhow!(
                "{}: cannot read the checkpoint: {e}",
                path.display()
            ))
        }
    };
    let (c, _): (SimulateCheckpoint, usize) =
        bincode::serde::decode_from_slice(&bytes, bincode::config::standard()).map_err(|e| {
            anyhow::anyhow!(
                "{}: not a `sweep simulate` checkpoint ({e})",
                path.display()
            )
        })?;
    if c.params_json != serde_json::to_string(job)? {
        anyhow::bail!(
            "{}: the checkpoint is of another job (other arguments); remove it, or give the arguments it was made with: {}",
            path.display(),
            c.params_json
        );
    }
    let sim = Simulation::restore(job, &c.state)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(Some((sim, c)))
}

/// Write the checkpoint beside its place and rename it there (never a torn file).
/// Write the run so far to `path` atomically (a sibling file, then a rename):
/// a crash mid-write leaves the previous checkpoint.
fn write_checkpoint(
    path: &Path,
    params_json: &str,
    sim: &Simulation,
    samples: &[Sample],
    end_pressure: &[(Phase, f64)],
    wall_seconds: f64,
) -> anyhow::Result<()> {
    let c = SimulateCheckpoint {
        params_json: params_json.to_string(),
        state: sim.checkpoint(),
        samples: samples.to_vec(),
        end_pressure: end_pressure.to_vec(),
        wall_seconds,
    };
    let bytes = bincode::serde::encode_to_vec(&c, bincode::config::standard())?;
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes).with_context(|| format!("{}: cannot write", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(())
}

pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let job = args.job()?;
    let params_json = serde_json::to_string(&job)?;
    let JobSoFar {
        mut sim,
        mut samples,
        mut end_pressure,
        wall_before,
    } = start_or_resume(args, &job)?;
    let request = args.snapshot_request(&job)?;
    let mut snapshots = SnapshotFiles::open(args)?;
    // The point at the step resumed from may not have been written before
    // the interruption: it is written again (the same bytes).
    let mut points = SnapshotCursor::new(
        sim.snapshot_points(&request),
        sim.state().step.checked_sub(1),
    );
    let mut progress = RunProgress::new(sim.plan().total_steps());
    let started = Instant::now();
    let mut last_checkpoint = Instant::now();
    // Chunks of about 2e6 particle-steps keep the bar lively without cost.
    let chunk = sim.chunk_steps(100);
    // Instantaneous pressure (MPa) on the last step of each phase: end_pressure.
    let outcome = loop {
        if sim.is_done() {
            break Ok(());
        }
        if let Some(files) = &mut snapshots {
            files.write_due(&sim, &mut points)?;
        }
        let phase = sim.phase();
        let to_point = points.steps_to_next(sim.state().step);
        match sim.run(chunk.min(to_point), &mut samples) {
            Ok(status) => {
                if status.phase_ended {
                    let p = sim.units().stress_to_mpa(sim.last_observables().pressure());
                    end_pressure.push((phase, p));
                }
                if let Some(path) = &args.checkpoint {
                    if status.phase_ended || last_checkpoint.elapsed() >= CHECKPOINT_EVERY {
                        write_checkpoint(
                            path,
                            &params_json,
                            &sim,
                            &samples,
                            &end_pressure,
                            wall_before + started.elapsed().as_secs_f64(),
                        )?;
                        last_checkpoint = Instant::now();
                    }
                }
                progress.show(&sim, started);
            }
            Err(e) => break Err(e),
        }
    };
    progress.bar.finish_and_clear();
    if let (Some(files), true) = (&mut snapshots, outcome.is_ok()) {
        files.write_due(&sim, &mut points)?;
        files.finish(&sim, points.taken())?;
    }
    let wall = wall_before + started.elapsed().as_secs_f64();
    if let (Some(path), true) = (&args.checkpoint, sim.is_done()) {
        write_checkpoint(path, &params_json, &sim, &samples, &end_pressure, wall)?;
    }
    if let Some(path) = &args.out {
        write_csv(path, &samples)?;
    }
    outcome.with_context(|| {
        format!(
            "job (seed {}, ε = {:e}) stopped",
            job.seed, job.strain_per_step
        )
    })?;

    print_summary(args, &job, &sim, &samples, &end_pressure, wall)
}

/// A job as far as it has run: new, or restored from `--checkpoint`.
struct JobSoFar {
    sim: Simulation,
    samples: Vec<Sample>,
    /// Instantaneous pressure (MPa) on the last step of each phase ended.
    end_pressure: Vec<(Phase, f64)>,
    /// Wall time of the runs before this one.
    wall_before: f64,
}

/// The job from its checkpoint when `--checkpoint` names one that exists
/// (saying so), else from its start.
fn start_or_resume(args: &SimulateArgs, job: &ValidParams) -> anyhow::Result<JobSoFar> {
    let resumed = match &args.checkpoint {
        Some(path) => read_checkpoint(path, job)?,
        None => None,
    };
    let (sim, samples, end_pressure, wall_before) = match resumed {
        Some((sim, c)) => {
            errln!(
                "resuming from {} at step {} of {}",
                args.checkpoint.as_ref().expect("given").display(),
                sim.state().step,
                sim.plan().total_steps()
            );
            (sim, c.samples, c.end_pressure, c.wall_seconds)
        }
        None => (Simulation::new(job)?, Vec::new(), Vec::new(), 0.0),
    };
    Ok(JobSoFar {
        sim,
        samples,
        end_pressure,
        wall_before,
    })
}

/// A job's progress: a bar on a terminal, else a line every 30 s on stderr.
struct RunProgress {
    bar: ProgressBar,
    terminal: bool,
    total: u64,
    last_line: Instant,
}

impl RunProgress {
    fn new(total: u64) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = if terminal {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {percent:>3}% eta {eta} {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar
        } else {
            ProgressBar::hidden()
        };
        RunProgress {
            bar,
            terminal,
            total,
            last_line: Instant::now(),
        }
    }

    /// Show where the job is (`started`: when this run began).
    fn show(&mut self, sim: &Simulation, started: Instant) {
        let total = self.total;
        if !self.terminal && self.last_line.elapsed() >= std::time::Duration::from_secs(30) {
            // Off a terminal, a progress line every 30 s.
            self.last_line = Instant::now();
            let done = sim.state().step as f64 / total.max(1) as f64;
            let elapsed = started.elapsed().as_secs_f64();
            let o = sim.last_observables();
            errln!(
                "progress: step {} of {} ({:.1}%), {}, ρ = {:.4}, p = {:.1} MPa, elapsed {}",
                sim.state().step,
                total,
                100.0 * done,
                sim.phase(),
                o.density,
                sim.units().stress_to_mpa(o.pressure()),
                crate::runner::report::human_duration(elapsed)
            );
        }
        let o = sim.last_observables();
        self.bar.set_position(sim.state().step);
        self.bar.set_message(format!(
            "{} ρ={:.4} p={:.1} MPa",
            sim.phase(),
            o.density,
            sim.units().stress_to_mpa(o.pressure())
        ));
    }
}

/// The summary of a finished job, on stdout.
fn print_summary(
    args: &SimulateArgs,
    job: &JobParams,
    sim: &Simulation,
    samples: &[Sample],
    end_pressure: &[(Phase, f64)],
    wall: f64,
) -> anyhow::Result<()> {
    let steps = sim.state().step;
    let per = wall * 1e9 / (steps as f64 * job.particles as f64);
    let last_of = |phase: Phase| samples.iter().rev().find(|s| s.phase == phase);
    let mpa = |s: Option<&Sample>| {
        s.map(|s| format!("{:.2} MPa", s.pressure_mpa))
            .unwrap_or_else(|| "n/a".into())
    };
    let last = samples.last();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "job: N = {}, ε = {:e} per step (v = {:.3e} 1/s), seed {}, laws {}",
        job.particles,
        job.strain_per_step,
        sim.params().strain_rate_per_s(),
        job.seed,
        sim.coefficients().laws.describe()
    )?;
    writeln!(
        out,
        "steps: {steps} ({} pre-relaxation, {} compression, {} post-relaxation)",
        sim.plan().pre_relax_steps,
        sim.plan().compression.steps,
        sim.plan().post_relax_steps
    )?;
    writeln!(
        out,
        "wall time: {wall:.2} s ({per:.2} ns per particle-step)"
    )?;
    writeln!(out, "kernel backend: {}", sim.backend())?;
    writeln!(out, "final density: {:.6}", sim.density())?;
    writeln!(
        out,
        "neighbour list: {} rebuilds (every {:.0} steps)",
        sim.state().rebuilds,
        steps as f64 / sim.state().rebuilds.max(1) as f64
    )?;
    // The last step's value, and the mean of the last sample block beside it.
    let at_end = |phase: Phase| {
        let instant = end_pressure
            .iter()
            .find(|(p, _)| *p == phase)
            .map(|(_, v)| *v);
        match instant {
            Some(v) => format!("{v:.2} MPa (last block mean {})", mpa(last_of(phase))),
            None => "n/a".into(),
        }
    };
    writeln!(
        out,
        "pressure at the end of compression: {}",
        at_end(Phase::Compression)
    )?;
    writeln!(
        out,
        "pressure at the end of relaxation: {}",
        at_end(Phase::PostRelax)
    )?;
    if let Some(s) = last {
        writeln!(out, "coordination number: {:.3}", s.coordination)?;
        writeln!(out, "bonds: {:.0}", s.bonds)?;
    }
    let ledger = sim.ledger();
    let held = sim.held();
    let zj = |v: f64| sim.units().energy_to_zj(v);
    writeln!(
        out,
        "energy ledger (zJ{}): work {:.4e} = held change {:.4e} + viscous {:.4e} + slip {:.4e} + breakage {:.4e} + imbalance {:.3e} ({:.2e} relative)",
        if ledger.since_step > 0 {
            format!(", from step {}", ledger.since_step)
        } else {
            String::new()
        },
        zj(ledger.work.value()),
        zj(held.total() - ledger.initial.total()),
        zj(ledger.viscous.value()),
        zj(ledger.slip.value()),
        zj(ledger.breakage.value()),
        zj(ledger.imbalance(&held)),
        ledger.relative_imbalance(&held)
    )?;
    if let Some(path) = &args.out {
        writeln!(
            out,
            "trajectory: {} samples in {}",
            samples.len(),
            path.display()
        )?;
    }
    Ok(())
}

fn write_csv(path: &PathBuf, samples: &[Sample]) -> anyhow::Result<()> {
    let file = std::fs::File::create(path)
        .with_context(|| format!("{}: cannot create", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "{}", Sample::CSV_HEADER)?;
    for s in samples {
        writeln!(w, "{}", s.csv_row())?;
    }
    w.flush()
        .with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(())
}

/// `--snapshots DIR`: one file per snapshot point and an index.
struct SnapshotFiles {
    dir: PathBuf,
    format: super::snapshot::SnapshotFormat,
}

impl SnapshotFiles {
    fn open(args: &SimulateArgs) -> anyhow::Result<Option<Self>> {
        let Some(dir) = &args.snapshots else {
            return Ok(None);
        };
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--snapshots {}: cannot create the folder", dir.display()))?;
        Ok(Some(SnapshotFiles {
            dir: dir.clone(),
            format: args.snapshot_format,
        }))
    }

    fn extension(&self) -> &'static str {
        use super::snapshot::SnapshotFormat as F;
        match self.format {
            F::Dump => "dump",
            F::Xyz => "xyz",
            F::Csv => "csv",
        }
    }

    /// Write the files of the points due at the current step (atomically:
    /// a sibling file, then a rename).
    fn write_due(&mut self, sim: &Simulation, points: &mut SnapshotCursor) -> anyhow::Result<()> {
        for p in points.take_due(sim.state().step) {
            let snapshot = Snapshot::of(sim, "simulate");
            let name = format!("step-{:012}.{}", p.step, self.extension());
            let path = self.dir.join(&name);
            let tmp = self.dir.join(format!(".{name}.tmp"));
            let mut w = std::io::BufWriter::new(
                std::fs::File::create(&tmp)
                    .with_context(|| format!("cannot write {}", tmp.display()))?,
            );
            self.format.write(&snapshot, &mut w)?;
            w.flush()?;
            drop(w);
            std::fs::rename(&tmp, &path)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(())
    }

    /// The index of every file written (after a resume, the earlier run's
    /// too: the points are the job's, all written once it is done).
    fn finish(&self, sim: &Simulation, written: &[SnapshotPoint]) -> anyhow::Result<()> {
        let path = self.dir.join("index.csv");
        let mut text = String::from("step,label,density,time_ns,file\n");
        let dt_ns = sim.params().dt_ns();
        for p in written {
            text.push_str(&format!(
                "{},\"{}\",{},{},step-{:012}.{}\n",
                p.step,
                p.label,
                p.density,
                p.step as f64 * dt_ns,
                p.step,
                self.extension()
            ));
        }
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    }
}
