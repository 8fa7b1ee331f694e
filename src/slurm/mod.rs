//! Scale-out through Slurm: the manifest of a submission, the balance of its
//! jobs over array tasks, the batch script, and what Slurm says of the tasks
//! (`sbatch`, `squeue`, `scontrol`: Slurm's own commands; no scheduler or
//! daemon of ours). Each task runs `sweep worker` on its share into its own
//! shard database and reports its progress through its own JSON file; the
//! store merges the shards (`store::shards`).
//!
//! This module depends on `sweep` (jobs), `provenance` and, to seed the
//! shards (`seed.rs`), `store`: it speaks no SQL of its own and does not run
//! the engine.

pub mod seed;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};

/// Format of `manifest.json`.
pub const MANIFEST_FORMAT: u32 = 1;

/// What a submission asks its array tasks to run: written by `sweep submit`
/// beside the batch script, read by each task's `sweep worker`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    pub campaign: String,
    /// The spec file as given to `sweep submit`, and its text then: the
    /// worker expands the same text, so its job ids are checked, not trusted.
    pub spec_file: String,
    pub spec_text: String,
    pub spec_hash: String,
    pub model_version: u32,
    pub program_version: String,
    pub build_id: String,
    pub created_at: String,
    pub checkpoint_every_s: f64,
    pub cpus_per_task: usize,
    pub tasks: Vec<ManifestTask>,
}

/// One array task: its shard and its jobs, longest first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestTask {
    pub task: usize,
    /// Absolute path of its shard database.
    pub shard: PathBuf,
    /// Absolute path of its progress file.
    pub progress: PathBuf,
    /// Particle-steps still to run at submission.
    pub planned_cost: f64,
    pub jobs: Vec<ManifestJob>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestJob {
    pub id: String,
    pub variant: String,
    pub rate: String,
    pub seed: u64,
    /// Particle-steps still to run at submission.
    pub cost: f64,
}

impl Manifest {
    /// Read a manifest, naming the file in every error.
    pub fn read(path: &Path) -> Result<Manifest, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read the manifest: {e}", path.display()))?;
        let m: Manifest = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a sweep manifest: {e}", path.display()))?;
        if m.format != MANIFEST_FORMAT {
            return Err(format!(
                "{}: format: manifest format {} is not the {MANIFEST_FORMAT} this program reads",
                path.display(),
                m.format
            ));
        }
        Ok(m)
    }
}

/// A Slurm time limit (`MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`,
/// `D-HH:MM:SS`) in seconds.
pub fn parse_time_limit(text: &str) -> Result<u64, String> {
    let bad = || {
        format!(
            "must be a Slurm time limit such as 02:00:00, 90 (minutes) or 1-12:00:00, got {text:?}"
        )
    };
    let (days, rest) = match text.split_once('-') {
        Some((d, r)) => (d.parse::<u64>().map_err(|_| bad())?, r),
        None => (0, text),
    };
    let parts: Vec<u64> = rest
        .split(':')
        .map(|p| p.parse::<u64>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    let seconds = match (text.contains('-'), parts.as_slice()) {
        (false, [m]) => m * 60,
        (false, [m, s]) => m * 60 + s,
        (_, [h, m, s]) => h * 3600 + m * 60 + s,
        (true, [h]) => h * 3600,
        (true, [h, m]) => h * 3600 + m * 60,
        _ => return Err(bad()),
    };
    let total = days * 86_400 + seconds;
    if total == 0 {
        return Err(bad());
    }
    Ok(total)
}

/// Seconds before the time limit at which Slurm signals the task to
/// checkpoint: two minutes, or a quarter of a short limit (at least 10 s).
pub fn signal_grace(limit_s: Option<u64>) -> u64 {
    match limit_s {
        Some(l) if l < 480 => (l / 4).max(10),
        _ => 120,
    }
}

/// What the batch script is made of.
#[derive(Clone, Debug)]
pub struct ScriptOptions {
    pub job_name: String,
    pub tasks: usize,
    pub cpus_per_task: usize,
    pub time: Option<String>,
    pub partition: Option<String>,
    pub account: Option<String>,
    pub sbatch_args: Vec<String>,
    /// Seconds before the limit at which Slurm sends TERM.
    pub signal_grace_s: u64,
    /// Absolute folder of the submission (logs go there).
    pub dir: PathBuf,
    /// Where the tasks start (the submitter's working directory).
    pub workdir: PathBuf,
    pub sweep_binary: PathBuf,
    pub manifest: PathBuf,
}

/// A word for bash, single-quoted.
fn quote(word: &str) -> String {
    if !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:@%+,".contains(c))
    {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// The batch script of a submission.
///
/// The worker runs as a job step (`srun`), so `scancel --signal=TERM` (which
/// signals a job's steps) reaches it; the signal Slurm sends before the time
/// limit goes to the batch shell (`B:`), which passes it on to the step the
/// same way (`scancel --signal=TERM` of its own job: srun itself, sent TERM,
/// kills its step instead of passing the signal on). On TERM the
/// worker checkpoints its running jobs and exits with 130. Near the time
/// limit the task then requeues itself (`--requeue`); stopped by a user, it
/// stays stopped, and `sweep submit` run again resubmits its jobs.
pub fn script(o: &ScriptOptions) -> String {
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# Written by `sweep submit`: {} array task(s) of the jobs in {}.\n",
        o.tasks,
        o.manifest.display()
    ));
    s.push_str("# Each task runs `sweep worker` on its share into its own shard database\n");
    s.push_str("# (task-<k>.sqlite here); `sweep merge` brings the shards into the campaign's.\n");
    let mut directive = |text: String| s.push_str(&format!("#SBATCH {text}\n"));
    directive(format!("--job-name={}", quote(&o.job_name)));
    directive(format!("--array=0-{}", o.tasks.saturating_sub(1)));
    directive("--ntasks=1".into());
    directive(format!("--cpus-per-task={}", o.cpus_per_task));
    if let Some(t) = &o.time {
        directive(format!("--time={}", quote(t)));
    }
    if let Some(p) = &o.partition {
        directive(format!("--partition={}", quote(p)));
    }
    if let Some(a) = &o.account {
        directive(format!("--account={}", quote(a)));
    }
    directive(format!("--signal=B:TERM@{}", o.signal_grace_s));
    directive("--requeue".into());
    directive("--open-mode=append".into());
    directive(format!(
        "--output={}",
        quote(&o.dir.join("task-%a.out").display().to_string())
    ));
    directive(format!(
        "--chdir={}",
        quote(&o.workdir.display().to_string())
    ));
    for a in &o.sbatch_args {
        directive(quote(a));
    }
    s.push_str(&format!(
        r#"set -u
echo "sweep task ${{SLURM_ARRAY_TASK_ID}} (job ${{SLURM_JOB_ID}}, restart ${{SLURM_RESTART_COUNT:-0}}) on $(hostname) at $(date -u +%FT%TZ)"
srun --ntasks=1 --cpus-per-task={cpus} {sweep} worker {manifest} --task "$SLURM_ARRAY_TASK_ID" --jobs {cpus} &
pid=$!
signalled=
trap 'signalled=1; scancel --signal=TERM "$SLURM_JOB_ID" 2>/dev/null || kill -TERM "$pid" 2>/dev/null' TERM
wait "$pid"; rc=$?
if [ -n "$signalled" ]; then wait "$pid"; rc=$?; fi
if [ "$rc" -eq 130 ] && [ -n "$signalled" ]; then
  # Checkpointed on a signal: near the time limit, back into the queue.
  read -r state left <<<"$(squeue -h -j "$SLURM_JOB_ID" -o '%T %L' 2>/dev/null)"
  secs=$(printf '%s\n' "${{left:-}}" | awk -F'[-:]' '/^[0-9][0-9:-]*$/ {{split("1 60 3600 86400", m, " "); s = 0; for (i = NF; i >= 1; i--) s += $i * m[NF - i + 1]; print s; exit}} {{print -1}}')
  if [ "${{state:-}}" = RUNNING ] && [ "$secs" -ge 0 ] && [ "$secs" -le {requeue_within} ]; then
    echo "time limit in ${{secs}} s: requeueing task ${{SLURM_ARRAY_TASK_ID}}"
    scontrol requeue "$SLURM_JOB_ID"
  fi
fi
echo "sweep task ${{SLURM_ARRAY_TASK_ID}} exits with $rc at $(date -u +%FT%TZ)"
exit "$rc"
"#,
        cpus = o.cpus_per_task,
        sweep = quote(&o.sweep_binary.display().to_string()),
        manifest = quote(&o.manifest.display().to_string()),
        requeue_within = o.signal_grace_s + 60,
    ));
    s
}

/// Submit a batch script; Slurm's job id of the array.
pub fn sbatch(script: &Path) -> Result<String, String> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| format!("cannot run sbatch (is Slurm installed, SLURM_CONF set?): {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text
        .trim()
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(format!("sbatch answered {text:?}, not a job id"));
    }
    Ok(id)
}

/// The state Slurm gives each task of an array job (`PENDING`, `RUNNING`,
/// `COMPLETED`, `FAILED`, `CANCELLED`, …): `squeue` for the queued and
/// running ones, `scontrol` for those that ended recently. Err when neither
/// command can be run (no Slurm on this machine).
pub fn task_states(array_job_id: &str) -> Result<BTreeMap<usize, String>, String> {
    let mut states = BTreeMap::new();
    let mut ran = false;
    if let Ok(out) = Command::new("scontrol")
        .args(["-o", "show", "job", array_job_id])
        .output()
    {
        ran = true;
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            let field = |name: &str| {
                line.split_whitespace()
                    .find_map(|w| w.strip_prefix(name))
                    .map(str::to_string)
            };
            if let (Some(task), Some(state)) = (field("ArrayTaskId="), field("JobState=")) {
                // A pending array's remaining tasks show as a range: 2-3 or 1,3.
                for t in expand_tasks(&task) {
                    states.insert(t, state.clone());
                }
            }
        }
    }
    if let Ok(out) = Command::new("squeue")
        .args(["-h", "-r", "-j", array_job_id, "-o", "%K %T"])
        .output()
    {
        ran = true;
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            let mut w = line.split_whitespace();
            if let (Some(task), Some(state)) = (w.next(), w.next()) {
                for t in expand_tasks(task) {
                    states.insert(t, state.to_string());
                }
            }
        }
    }
    if ran {
        Ok(states)
    } else {
        Err("neither squeue nor scontrol can be run here".into())
    }
}

/// `3`, `0-3`, `1,3,5-6`, `0-7%2` as task indices.
fn expand_tasks(text: &str) -> Vec<usize> {
    let text = text.split('%').next().unwrap_or("");
    let mut out = Vec::new();
    for part in text.trim_matches(|c| c == '[' || c == ']').split(',') {
        match part.split_once('-') {
            Some((a, b)) => {
                if let (Ok(a), Ok(b)) = (a.parse::<usize>(), b.parse::<usize>()) {
                    out.extend(a..=b);
                }
            }
            None => {
                if let Ok(a) = part.parse::<usize>() {
                    out.push(a);
                }
            }
        }
    }
    out
}

/// Whether a task in this Slurm state runs, or will run, on its own.
pub fn is_live(state: &str) -> bool {
    matches!(
        state,
        "PENDING"
            | "RUNNING"
            | "CONFIGURING"
            | "COMPLETING"
            | "REQUEUED"
            | "REQUEUE_HOLD"
            | "REQUEUE_FED"
            | "RESIZING"
            | "SUSPENDED"
            | "STOPPED"
            | "SIGNALING"
            | "STAGE_OUT"
    )
}

/// What a task says of itself, rewritten (atomically) as it goes: read by
/// `sweep status` without opening the shard.
/// Where an array task's worker stands (its progress file's `state`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskState {
    #[default]
    Running,
    /// Every job of the task ended (done or failed).
    Finished,
    /// Checkpointed on a signal, jobs left.
    Interrupted,
    /// A database error stopped it.
    Stopped,
}

impl std::fmt::Display for TaskState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TaskState::Running => "running",
            TaskState::Finished => "finished",
            TaskState::Interrupted => "interrupted",
            TaskState::Stopped => "stopped",
        })
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    pub task: usize,
    pub slurm_job_id: Option<String>,
    pub restarts: u32,
    pub host: String,
    pub pid: u32,
    pub state: TaskState,
    pub started_at: String,
    pub updated_at: String,
    /// Unix seconds of `started_at` and `updated_at`, for rates.
    pub started_unix: f64,
    pub updated_unix: f64,
    pub jobs: usize,
    pub done: usize,
    pub failed: usize,
    pub running: usize,
    /// Particle-steps of the task's jobs, and committed so far (at the
    /// start of this run of the task, and now).
    pub cost: f64,
    pub cost_done_at_start: f64,
    pub cost_done: f64,
    /// (job, message) of each failed job.
    pub failures: Vec<(String, String)>,
}

impl Progress {
    /// Write to `path` through a temporary file and a rename: a reader sees
    /// the old content or the new, never half of it.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        std::fs::write(
            &tmp,
            serde_json::to_string_pretty(self).expect("progress serialises"),
        )?;
        std::fs::rename(&tmp, path)
    }

    /// The progress file of a task, if it has written one.
    pub fn read(path: &Path) -> Option<Progress> {
        serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
    }

    /// Seconds left at the speed of this run of the task, if measured.
    pub fn eta_seconds(&self) -> Option<f64> {
        let elapsed = self.updated_unix - self.started_unix;
        let rate = (self.cost_done - self.cost_done_at_start) / elapsed;
        (elapsed > 0.0 && rate > 0.0).then(|| (self.cost - self.cost_done).max(0.0) / rate)
    }
}

/// Unix time now, in seconds.
pub fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_limits_parse_as_slurm_writes_them() {
        assert_eq!(parse_time_limit("90"), Ok(5400));
        assert_eq!(parse_time_limit("10:30"), Ok(630));
        assert_eq!(parse_time_limit("02:00:00"), Ok(7200));
        assert_eq!(parse_time_limit("1-12"), Ok(129_600));
        assert_eq!(parse_time_limit("1-00:00:10"), Ok(86_410));
        assert!(parse_time_limit("two hours").is_err());
        assert!(parse_time_limit("0").is_err());
        assert_eq!(signal_grace(Some(7200)), 120);
        assert_eq!(signal_grace(Some(120)), 30);
        assert_eq!(signal_grace(None), 120);
    }

    #[test]
    fn array_task_lists_expand() {
        assert_eq!(expand_tasks("3"), vec![3]);
        assert_eq!(expand_tasks("0-3"), vec![0, 1, 2, 3]);
        assert_eq!(expand_tasks("1,3,5-6"), vec![1, 3, 5, 6]);
        assert_eq!(expand_tasks("[0-2%1]"), vec![0, 1, 2]);
        assert_eq!(expand_tasks("N/A"), Vec::<usize>::new());
    }

    #[test]
    fn bash_words_are_quoted() {
        assert_eq!(quote("/a/b.json"), "/a/b.json");
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), r"'it'\''s'");
    }
}
