//! Scale-out on a real Slurm cluster (issue 16): `sweep submit --slurm`,
//! the array tasks' `sweep worker`, `sweep merge` and `sweep status`,
//! against a single-node Slurm (slurmctld, slurmd, MUNGE from Debian's
//! packages) that this test starts and stops itself
//! (`scripts/slurm/local-cluster.sh`).
//!
//! Where Slurm is not installed and cannot be (no root, no apt), the cluster
//! test fails and says so: it never passes without a cluster.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use crate::common;
use crate::common::cli::{count, samples_hash, sweep};
use rusqlite::Connection;

const SMOKE: &str = "sweeps/smoke.json";

/// A spec whose slow jobs run long enough (seconds) to be stopped mid-run.
const INTERRUPT_SPEC: &str = r#"{
  "name": "interrupt",
  "particles": 300,
  "protocol": {
    "pre_relax_ns": 0.05,
    "post_relax_ns": 0.1,
    "sampling": {"pre_relax_interval_ns": 0.01, "density_step": 0.01,
                 "post_relax_first_ns": 0.002, "post_relax_per_decade": 5}
  },
  "rates": [
    {"name": "fast", "strain_per_step": 1e-5, "seeds": 1},
    {"name": "slow", "strain_per_step": 1.5e-6, "seeds": 2}
  ],
  "analysis": {"reference_rate": "fast"}
}"#;

/// Two variants; every job of the second blows up (dt = 4 T, past the
/// bonded tangential spring's 2.5 T).
const FAILING_SPEC: &str = r#"{
  "name": "failing",
  "particles": 100,
  "protocol": {"pre_relax_ns": 0.05, "post_relax_ns": 0.05, "target_density": 0.85},
  "axes": [{}, {"protocol.dt_factor": [4.0]}],
  "rates": [{"name": "fast", "strain_per_step": 1e-4, "seeds": 2}]
}"#;

/// The local cluster of this test: started in `new`, stopped on drop (also
/// when an assertion fails).
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
}

fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm/local-cluster.sh")
}

impl Cluster {
    fn new() -> Cluster {
        let have = |b: &str| {
            Command::new("sh")
                .args(["-c", &format!("command -v {b}")])
                .output()
                .is_ok_and(|o| o.status.success())
        };
        if !(have("slurmctld") && have("slurmd") && have("munged") && have("sbatch")) {
            let out = Command::new(script()).arg("install").output().unwrap();
            assert!(
                out.status.success(),
                "Slurm is not installed and could not be installed here, so the Slurm tests cannot run \
                 (they need root and Debian's slurm-wlm and munge packages; `.ci/run` installs them):\n{}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let dir = tempfile::Builder::new()
            .prefix("sweep-slurm-")
            .tempdir_in("/tmp")
            .unwrap();
        // The daemons (munged, slurmd) run as their own users.
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
        let out = Command::new(script())
            .arg("start")
            .env("SLURM_LOCAL_DIR", dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "the local Slurm cluster did not start:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let conf = dir.path().join("etc/slurm.conf");
        Cluster { dir, conf }
    }

    /// A Slurm client command against this cluster; its stdout.
    fn run(&self, program: &str, args: &[&str]) -> String {
        let out = Command::new(program)
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{program} {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    }

    /// `sweep ARGS` with this cluster's SLURM_CONF: (exit code, stdout, stderr).
    fn sweep(&self, args: &[&str]) -> (i32, String, String) {
        let out = sweep()
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .output()
            .unwrap();
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8(out.stdout).unwrap(),
            String::from_utf8(out.stderr).unwrap(),
        )
    }

    fn sweep_ok(&self, args: &[&str]) -> String {
        let (code, out, err) = self.sweep(args);
        assert_eq!(code, 0, "sweep {args:?}:\n{out}\n{err}");
        out
    }

    /// Submit; the array job id.
    fn submit(&self, spec: &Path, db: &Path, extra: &[&str]) -> String {
        let mut args = vec![
            "submit",
            spec.to_str().unwrap(),
            "--slurm",
            "--db",
            db.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        array_id(&self.sweep_ok(&args))
    }

    /// Whether any task of the array is still queued or running.
    fn live(&self, array: &str) -> bool {
        !self
            .run("squeue", &["-h", "-r", "-j", array, "-o", "%i"])
            .trim()
            .is_empty()
    }

    /// `JobState` of each task of an array job, from scontrol.
    fn states(&self, array: &str) -> Vec<(usize, String, String)> {
        let text = self.run("scontrol", &["-o", "show", "job", array]);
        let mut out: Vec<(usize, String, String)> = text
            .lines()
            .filter_map(|l| {
                let field = |n: &str| {
                    l.split_whitespace()
                        .find_map(|w| w.strip_prefix(n))
                        .map(str::to_string)
                };
                Some((
                    field("ArrayTaskId=")?.parse().ok()?,
                    field("JobState=")?,
                    field("ExitCode=")?,
                ))
            })
            .collect();
        out.sort();
        out
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(script())
            .arg("stop")
            .env("SLURM_LOCAL_DIR", self.dir.path())
            .env("SLURM_CONF", &self.conf)
            .output();
    }
}

/// The array job id that `sweep submit` printed.
fn array_id(out: &str) -> String {
    out.lines()
        .find_map(|l| l.strip_prefix("submitted Slurm array job "))
        .and_then(|l| l.split(':').next())
        .unwrap_or_else(|| panic!("no array job id in:\n{out}"))
        .to_string()
}

/// Poll `done` (every 0.2 s) until it holds, or fail after `limit`.
fn wait_until(what: &str, limit: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < limit, "timed out after {limit:?}: {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// (status, steps) of each job of a database, by id.
fn job_rows(db: &Path) -> Vec<(String, String, i64, i64)> {
    let conn = Connection::open(db).unwrap();
    let mut st = conn
        .prepare("SELECT id, status, steps, attempts FROM jobs ORDER BY id")
        .unwrap();
    st.query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
        .unwrap()
        .map(Result::unwrap)
        .collect()
}

/// A job of the shard that is running with a committed checkpoint.
fn running_with_checkpoint(shard: &Path) -> bool {
    shard.exists()
        && Connection::open_with_flags(shard, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
            .and_then(|c| {
                c.query_row(
                    "SELECT COUNT(*) FROM jobs WHERE status = 'running' AND steps > 0 AND steps < total_steps / 2",
                    [],
                    |r| r.get::<_, i64>(0),
                )
            })
            .is_ok_and(|n| n > 0)
}

/// Submit `tasks` tasks checkpointing every 0.3 s, and wait until task 0
/// runs a job that has committed a checkpoint before its middle; the array id.
fn submit_until_checkpoint(
    cluster: &Cluster,
    spec: &Path,
    db: &Path,
    tasks: usize,
    submission: &Path,
) -> String {
    let tasks = tasks.to_string();
    let array = cluster.submit(spec, db, &["--tasks", &tasks, "--checkpoint-every", "0.3"]);
    wait_until(
        "task 0 running a job with a checkpoint",
        Duration::from_secs(120),
        || running_with_checkpoint(&submission.join("task-0.sqlite")),
    );
    array
}

/// `sweep run` of a spec on this machine: the reference samples.
fn local_run(spec: &Path, db: &Path) -> (String, usize) {
    let out = sweep()
        .args(["run", spec.to_str().unwrap(), "--db", db.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    samples_hash(db)
}

/// Summaries that do not depend on timing, per job.
fn summaries(db: &Path) -> Vec<(String, Vec<Option<f64>>)> {
    let conn = Connection::open(db).unwrap();
    let mut st = conn
        .prepare(
            "SELECT job_id, pressure_end_compression_mpa, pressure_end_relaxation_mpa, peak_pressure_mpa,
                    final_density, final_coordination, final_bonds FROM job_summaries ORDER BY job_id",
        )
        .unwrap();
    st.query_map([], |r| {
        Ok((
            r.get(0)?,
            (1..7).map(|k| r.get(k).unwrap()).collect::<Vec<_>>(),
        ))
    })
    .unwrap()
    .map(Result::unwrap)
    .collect()
}

#[test]
fn campaigns_on_a_real_slurm_cluster() {
    let work = tempfile::tempdir().unwrap();
    let cluster = Cluster::new();
    let started = Instant::now();
    array_of_four_tasks_merged_while_running(&cluster, work.path());
    eprintln!("array scenario: {:?}", started.elapsed());
    let interrupt = work.path().join("interrupt.json");
    std::fs::write(&interrupt, INTERRUPT_SPEC).unwrap();
    let reference = local_run(&interrupt, &work.path().join("interrupt-local.sqlite"));
    terminated_task_requeued(&cluster, work.path(), &interrupt, &reference);
    eprintln!("TERM scenario: {:?}", started.elapsed());
    killed_task_resubmitted(&cluster, work.path(), &interrupt, &reference);
    eprintln!("KILL scenario: {:?}", started.elapsed());
    failed_job_inside_a_task(&cluster, work.path());
    eprintln!("failure scenario: {:?}", started.elapsed());
}

/// The smoke campaign as 4 array tasks, merged again and again while the
/// tasks write, then once more: the samples of `sweep run`, bit for bit;
/// merging again adds nothing; shards that do not belong are refused.
fn array_of_four_tasks_merged_while_running(cluster: &Cluster, dir: &Path) {
    let local = dir.join("smoke-local.sqlite");
    let t = Instant::now();
    let reference = local_run(Path::new(SMOKE), &local);
    let local_wall = t.elapsed();
    let db = dir.join("smoke.sqlite");
    let t = Instant::now();
    let array = cluster.submit(
        Path::new(SMOKE),
        &db,
        &["--tasks", "4", "--checkpoint-every", "0.2"],
    );
    // A copy of the database as submit left it, for a merge of shards of
    // which one is damaged (below).
    let pristine = dir.join("smoke-pristine.sqlite");
    Connection::open(&db)
        .unwrap()
        .execute("VACUUM INTO ?1", [pristine.to_str().unwrap()])
        .unwrap();
    // Submitting again while the array is queued or running: nothing.
    let again = cluster.sweep_ok(&["submit", SMOKE, "--slurm", "--db", db.to_str().unwrap()]);
    assert!(again.contains("nothing to submit"), "{again}");
    let held = |word: &str| -> usize {
        again
            .split(word)
            .next()
            .and_then(|head| head.rsplit(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no count before {word:?} in {again}"))
    };
    assert_eq!(
        held(" done") + held(" running in Slurm"),
        8,
        "every job is done or held by a live task: {again}"
    );
    let early = cluster.sweep_ok(&["status", "--db", db.to_str().unwrap()]);
    assert!(
        early.contains("all tasks: 0 of 8 jobs done")
            && !early.contains(" 0 task(s) queued or running"),
        "status of a queued array: {early}"
    );
    let (mut merges, mut merges_with_samples_while_live) = (0, 0);
    while cluster.live(&array) {
        let before = count(&db, "SELECT COUNT(*) FROM samples");
        let out = cluster.sweep_ok(&["merge", "--db", db.to_str().unwrap()]);
        merges += 1;
        let after = count(&db, "SELECT COUNT(*) FROM samples");
        if after > before && cluster.live(&array) {
            merges_with_samples_while_live += 1;
        }
        assert!(out.contains("merged"), "{out}");
        assert!(
            t.elapsed() < Duration::from_secs(300),
            "array took too long"
        );
    }
    let array_wall = t.elapsed();
    cluster.sweep_ok(&["merge", "--db", db.to_str().unwrap()]);
    eprintln!(
        "smoke: sweep run {local_wall:?}, 4-task array {array_wall:?} (submit to the last task's end), {merges} merges while it ran"
    );
    assert!(
        merges_with_samples_while_live >= 1,
        "no merge brought samples in while tasks were writing ({merges} merges)"
    );
    let states = cluster.states(&array);
    assert_eq!(states.len(), 4, "{states:?}");
    for (task, state, exit) in &states {
        assert_eq!(
            (state.as_str(), exit.as_str()),
            ("COMPLETED", "0:0"),
            "task {task}"
        );
    }
    let merged = samples_hash(&db);
    assert_eq!(merged, reference, "merged samples differ from sweep run's");
    assert_eq!(summaries(&db), summaries(&local));
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        8
    );
    eprintln!(
        "samples hash: sweep run {} ({} rows), merged array {}",
        reference.0, reference.1, merged.0
    );

    // Idempotent: again, nothing new.
    let out = cluster.sweep_ok(&["merge", "--db", db.to_str().unwrap()]);
    assert!(
        out.contains("merged 4 shard(s): 0 new sample(s), 0 newer checkpoint(s)"),
        "{out}"
    );
    assert_eq!(samples_hash(&db), reference);
    let wall: f64 = Connection::open(&db)
        .unwrap()
        .query_row("SELECT SUM(wall_seconds) FROM jobs", [], |r| r.get(0))
        .unwrap();
    cluster.sweep_ok(&["merge", "--db", db.to_str().unwrap()]);
    let wall_again: f64 = Connection::open(&db)
        .unwrap()
        .query_row("SELECT SUM(wall_seconds) FROM jobs", [], |r| r.get(0))
        .unwrap();
    assert_eq!(wall, wall_again, "a second merge counted time twice");

    // status: Slurm's state per task, the work done from the shards.
    let status = cluster.sweep_ok(&["status", "--db", db.to_str().unwrap()]);
    assert!(
        status.contains(&format!("Slurm array job {array}: 4 task(s)")),
        "{status}"
    );
    assert_eq!(status.matches("COMPLETED").count(), 4, "{status}");
    assert!(status.contains("100.0%"), "{status}");
    assert!(
        status.contains(
            "all tasks: 8 of 8 jobs done, 0 failed, work done 100.0%; 0 task(s) queued or running"
        ),
        "{status}"
    );

    // Submitting again: nothing left.
    let out = cluster.sweep_ok(&["submit", SMOKE, "--slurm", "--db", db.to_str().unwrap()]);
    assert!(out.contains("nothing to submit"), "{out}");

    // One byte flipped in a shard: refused, the others merged (before the
    // shards below are swapped and edited).
    let sub = dir.join("smoke.slurm/001");
    damaged_shard_refused_and_the_rest_merged(cluster, &sub, &pristine, &reference);

    // Shards that do not belong are refused, and nothing is taken from them.
    let shard0 = sub.join("task-0.sqlite");
    let saved = std::fs::read(&shard0).unwrap();
    std::fs::copy(sub.join("task-1.sqlite"), &shard0).unwrap();
    let (code, _, err) = cluster.sweep(&["merge", "--db", db.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("task 0: refused")
            && err.contains("which the manifest does not give to task 0"),
        "{err}"
    );
    std::fs::write(&shard0, &saved).unwrap();
    Connection::open(&shard0)
        .unwrap()
        .execute("UPDATE campaigns SET model_version = 99", [])
        .unwrap();
    let (code, _, err) = cluster.sweep(&["merge", "--db", db.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("model version 99"), "{err}");
    assert_eq!(
        samples_hash(&db),
        reference,
        "a refused merge changed the database"
    );
}

/// One byte flipped in a shard's file, inside a finished job's sample: the
/// merge into the database as submit left it refuses that shard, naming the
/// job, and merges the other three; with the byte restored, all of it, the
/// samples of `sweep run`.
fn damaged_shard_refused_and_the_rest_merged(
    cluster: &Cluster,
    sub: &Path,
    pristine: &Path,
    reference: &(String, usize),
) {
    let shard = sub.join("task-2.sqlite");
    let (job, pressure): (String, f64) = Connection::open(&shard)
        .unwrap()
        .query_row(
            "SELECT job_id, pressure_mpa FROM samples WHERE phase = 'compression' ORDER BY job_id, step LIMIT 1 OFFSET 7",
            [],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    assert!(!shard.with_extension("sqlite-wal").exists());
    let mut bytes = std::fs::read(&shard).unwrap();
    let saved = bytes.clone();
    // SQLite stores a REAL as its 8 big-endian bytes: flip the last one's
    // lowest bit, where the file holds it.
    let needle = pressure.to_be_bytes();
    let at: Vec<usize> = bytes
        .windows(8)
        .enumerate()
        .filter(|(_, w)| *w == needle)
        .map(|(k, _)| k)
        .collect();
    assert_eq!(at.len(), 1, "the pressure {pressure} once in the file");
    bytes[at[0] + 7] ^= 1;
    std::fs::write(&shard, &bytes).unwrap();
    let task_jobs = count(
        pristine,
        "SELECT COUNT(*) FROM slurm_task_jobs WHERE task = 2",
    );
    let (code, out, err) = cluster.sweep(&["merge", "--db", pristine.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.contains("error: 1 shard(s) refused, nothing taken from them (the others are merged)"),
        "only task 2 is refused, and no error stops the others: {out}{err}"
    );
    assert!(
        err.contains("task 2: refused")
            && err.contains(&format!("job {job}: its samples do not match the hash")),
        "{err}"
    );
    assert_eq!(
        count(pristine, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        8 - task_jobs,
        "the other shards are merged: {out}{err}"
    );
    std::fs::write(&shard, &saved).unwrap();
    cluster.sweep_ok(&["merge", "--db", pristine.to_str().unwrap()]);
    assert_eq!(
        count(pristine, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        8
    );
    assert_eq!(&samples_hash(pristine), reference);
}

/// A task stopped by `scancel --signal=TERM` checkpoints and exits (130);
/// requeued, it resumes from its checkpoints: the samples of `sweep run`.
fn terminated_task_requeued(
    cluster: &Cluster,
    dir: &Path,
    spec: &Path,
    reference: &(String, usize),
) {
    let db = dir.join("term.sqlite");
    let sub = dir.join("term.slurm/001");
    let array = submit_until_checkpoint(cluster, spec, &db, 2, &sub);
    let task0 = format!("{array}_0");
    cluster.run("scancel", &["--signal=TERM", &task0]);
    wait_until("task 0 to end", Duration::from_secs(60), || {
        cluster
            .states(&array)
            .iter()
            .any(|(t, s, _)| *t == 0 && !matches!(s.as_str(), "RUNNING" | "PENDING" | "COMPLETING"))
    });
    let (_, state, exit) = cluster.states(&array).remove(0);
    assert_eq!(
        (state.as_str(), exit.as_str()),
        ("FAILED", "130:0"),
        "interrupted, checkpointed"
    );
    let progress = std::fs::read_to_string(sub.join("task-0.progress.json")).unwrap();
    assert!(
        progress.contains("\"state\": \"interrupted\""),
        "{progress}"
    );
    let shard_rows = job_rows(&sub.join("task-0.sqlite"));
    assert!(
        shard_rows.iter().any(|r| r.1 == "pending" && r.2 > 0),
        "a job left pending at its checkpoint: {shard_rows:?}"
    );
    cluster.run("scontrol", &["requeue", &task0]);
    // A requeued job waits for a begin time; let it start now.
    cluster.run(
        "scontrol",
        &["update", &format!("JobId={task0}"), "StartTime=now"],
    );
    wait_until("the array to end", Duration::from_secs(180), || {
        !cluster.live(&array)
    });
    cluster.sweep_ok(&["merge", "--db", db.to_str().unwrap()]);
    let log = std::fs::read_to_string(sub.join("task-0.out")).unwrap();
    assert!(log.contains("resume slow seed"), "{log}");
    assert_eq!(
        &samples_hash(&db),
        reference,
        "samples after TERM and requeue"
    );
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        3
    );
}

/// A task killed hard (`scancel --signal=KILL`): `sweep submit` again sends
/// only its unfinished jobs, which resume from their last checkpoints.
fn killed_task_resubmitted(
    cluster: &Cluster,
    dir: &Path,
    spec: &Path,
    reference: &(String, usize),
) {
    let db = dir.join("kill.sqlite");
    let first = dir.join("kill.slurm/001");
    let array = submit_until_checkpoint(cluster, spec, &db, 1, &first);
    cluster.run("scancel", &["--signal=KILL", &format!("{array}_0")]);
    wait_until(
        "the killed task to leave the queue",
        Duration::from_secs(60),
        || !cluster.live(&array),
    );
    // As a database older than checksums holds it: the checkpoint goes over
    // to the resubmission unverified (never given a checksum by the copy),
    // and the task that resumes from it says so.
    let unverified = Connection::open(first.join("task-0.sqlite"))
        .unwrap()
        .execute("UPDATE checkpoints SET checksum = NULL", [])
        .unwrap();
    assert!(unverified >= 1);
    let out = cluster.sweep_ok(&[
        "submit",
        spec.to_str().unwrap(),
        "--slurm",
        "--db",
        db.to_str().unwrap(),
    ]);
    let second = dir.join("kill.slurm/002");
    assert!(second.join("manifest.json").exists(), "{out}");
    let resubmitted: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(second.join("manifest.json")).unwrap())
            .unwrap();
    let jobs: usize = resubmitted["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["jobs"].as_array().unwrap().len())
        .sum();
    let done_before = count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'") as usize;
    assert_eq!(
        jobs + done_before,
        3,
        "only what is not done is resubmitted: {out}"
    );
    let partial = count(
        &db,
        "SELECT COUNT(*) FROM jobs WHERE status = 'pending' AND steps > 0",
    );
    assert!(partial >= 1, "the killed job's checkpoint was merged");
    let array2 = array_id(&out);
    wait_until("the resubmission to end", Duration::from_secs(180), || {
        !cluster.live(&array2)
    });
    cluster.sweep_ok(&["merge", "--db", db.to_str().unwrap()]);
    let logs: String = (0..resubmitted["tasks"].as_array().unwrap().len())
        .map(|t| std::fs::read_to_string(second.join(format!("task-{t}.out"))).unwrap())
        .collect();
    assert!(logs.contains("resume slow seed"), "{logs}");
    assert!(
        logs.contains("has no checksum (it was stored before sweep kept them): resumed unverified"),
        "{logs}"
    );
    assert_eq!(
        &samples_hash(&db),
        reference,
        "samples after KILL and resubmission"
    );
    // Resumed, not restarted: one attempt each.
    for (id, status, _, attempts) in job_rows(&db) {
        assert_eq!((status.as_str(), attempts), ("done", 1), "job {id}");
    }
    let out = cluster.sweep_ok(&[
        "submit",
        spec.to_str().unwrap(),
        "--slurm",
        "--db",
        db.to_str().unwrap(),
    ]);
    assert!(out.contains("nothing to submit"), "{out}");
}

/// A job that fails inside a task: the task's other jobs go on, and after
/// the merge the failure is in the database and in `sweep status`.
fn failed_job_inside_a_task(cluster: &Cluster, dir: &Path) {
    let spec = dir.join("failing.json");
    std::fs::write(&spec, FAILING_SPEC).unwrap();
    let db = dir.join("failing.sqlite");
    let array = cluster.submit(&spec, &db, &["--tasks", "2"]);
    wait_until("the array to end", Duration::from_secs(180), || {
        !cluster.live(&array)
    });
    cluster.sweep_ok(&["merge", "--db", db.to_str().unwrap()]);
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        2
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE status = 'failed' AND error <> ''"
        ),
        2
    );
    // Each task held one job of each variant: a failure did not stop its task.
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("failing.slurm/001/manifest.json")).unwrap(),
    )
    .unwrap();
    for t in manifest["tasks"].as_array().unwrap() {
        let variants: Vec<&str> = t["jobs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j["variant"].as_str().unwrap())
            .collect();
        assert_eq!(variants.len(), 2, "{manifest}");
        assert_ne!(variants[0], variants[1], "{manifest}");
    }
    let states = cluster.states(&array);
    assert!(
        states.iter().all(|(_, s, e)| s == "FAILED" && e == "3:0"),
        "exit 3: some jobs failed: {states:?}"
    );
    let status = cluster.sweep_ok(&["status", "--db", db.to_str().unwrap()]);
    assert!(status.contains("failures:"), "{status}");
    assert_eq!(status.matches("failed in task").count(), 2, "{status}");
    let out = cluster.sweep_ok(&[
        "submit",
        spec.to_str().unwrap(),
        "--slurm",
        "--db",
        db.to_str().unwrap(),
    ]);
    assert!(
        out.contains("2 failed (--retry-failed submits them)") && out.contains("nothing to submit"),
        "{out}"
    );
}

#[test]
fn dry_run_writes_the_manifest_and_the_script_and_submits_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("smoke.sqlite");
    let out = sweep()
        .args([
            "submit",
            SMOKE,
            "--slurm",
            "--tasks",
            "3",
            "--cpus-per-task",
            "2",
            "--time",
            "01:30:00",
        ])
        .args([
            "--partition",
            "short",
            "--sbatch-arg=--qos=test",
            "--dry-run",
            "--db",
        ])
        .arg(&db)
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for line in [
        "#SBATCH --array=0-2",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --time=01:30:00",
        "#SBATCH --partition=short",
        "#SBATCH --qos=test",
        "#SBATCH --signal=B:TERM@120",
        "#SBATCH --requeue",
        "dry run: nothing submitted",
        "8 to submit",
    ] {
        assert!(text.contains(line), "{line:?} missing:\n{text}");
    }
    assert!(!db.exists(), "a dry run created the database");
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("smoke.slurm/dry-run/manifest.json")).unwrap(),
    )
    .unwrap();
    let tasks = manifest["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 3);
    let mut ids: Vec<&str> = tasks
        .iter()
        .flat_map(|t| {
            t["jobs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| j["id"].as_str().unwrap())
        })
        .collect();
    assert_eq!(ids.len(), 8);
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 8, "every job once");
    // Balanced: no task holds more than the largest job above the mean.
    let loads: Vec<f64> = tasks
        .iter()
        .map(|t| t["planned_cost"].as_f64().unwrap())
        .collect();
    let largest = tasks
        .iter()
        .flat_map(|t| {
            t["jobs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| j["cost"].as_f64().unwrap())
        })
        .fold(0.0, f64::max);
    let mean = loads.iter().sum::<f64>() / 3.0;
    assert!(loads.iter().all(|&l| l <= mean + largest), "{loads:?}");
    // Without Slurm on the PATH a real submission fails, saying so, and
    // leaves no submission behind (record or folder).
    let out = sweep()
        .args(["submit", SMOKE, "--slurm", "--db"])
        .arg(&db)
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot run sbatch"), "{err}");
    assert!(!dir.path().join("smoke.slurm/001").exists());
    assert_eq!(count(&db, "SELECT COUNT(*) FROM slurm_submissions"), 0);
    assert_eq!(count(&db, "SELECT COUNT(*) FROM slurm_task_jobs"), 0);
    // Without --slurm, or with a bad time limit: a clear refusal.
    let err = common::cli::fails(&["submit", SMOKE, "--dry-run"]);
    assert!(err.contains("give --slurm"), "{err}");
    let err = common::cli::fails(&["submit", SMOKE, "--slurm", "--time", "soon", "--dry-run"]);
    assert!(err.contains("--time: must be a Slurm time limit"), "{err}");
}

#[test]
fn plan_gives_the_makespan_and_the_critical_path() {
    let (out, _) = common::cli::succeeds(&[
        "plan",
        "sweeps/paper.json",
        "--no-calibrate",
        "--workers",
        "1000",
        "--slurm",
        "--tasks",
        "250",
        "--cpus-per-task",
        "4",
    ]);
    // With more workers than jobs, the makespan is the longest job: v5.
    let line_of = |out: &str, head: &str| {
        out.lines()
            .find(|l| l.starts_with(head))
            .unwrap_or_else(|| panic!("{head} missing:\n{out}"))
            .to_string()
    };
    let line = |head: &str| line_of(&out, head);
    let critical = line("critical path:");
    assert!(critical.contains("v5 seed 1"), "{critical}");
    let number = |l: &str, after: &str| -> f64 {
        l.split(after)
            .nth(1)
            .unwrap()
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let longest = number(&critical, "needs ");
    let pool = number(&line("estimated wall time on 1000 worker(s)"), "first): ");
    let array = number(&line("makespan as a Slurm array"), "at once: ");
    assert_eq!(pool, longest);
    assert_eq!(array, longest);
    // One worker: the sum of the jobs, less the prefixes they share: each
    // seed's 10 ns of preliminary relaxation (338,054 steps of N = 1000) is
    // computed once, by its longest job; 291 jobs over 100 seeds skip 191.
    let (out, _) = common::cli::succeeds(&[
        "plan",
        "sweeps/paper.json",
        "--no-calibrate",
        "--workers",
        "1",
    ]);
    let estimate = line_of(&out, "estimated wall time on 1 worker(s)");
    assert!(
        estimate.contains("every job computing its own would take 1.3274e12 particle-steps"),
        "{estimate}"
    );
    let shared = number(&estimate, "first): ");
    let expected = 1.3274e12 - 191.0 * 338_054.0 * 1000.0;
    assert!(
        (shared - expected).abs() < 1e-4 * expected,
        "{shared:e} against {expected:e}: {estimate}"
    );
}
