//! Campaigns end to end: the real `sweep` binary on real specs and real
//! SQLite databases — plan, run, resume after SIGKILL and after Ctrl-C,
//! one writer, read-only queries, isolated failures, job identity.

use std::path::{Path, PathBuf};
use std::process::Command as StdCommand;

use crate::common::cli::{count, samples_hash, stderr_lines, sweep, sweep_child, wait_for_lines};
use rusqlite::Connection;

const SMOKE: &str = "sweeps/smoke.json";

fn run_to_completion(db: &Path, extra: &[&str]) -> String {
    let out = sweep()
        .args(["run", SMOKE, "--db", db.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(out.status.success(), "{err}");
    err
}

fn temp_db(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

#[test]
fn plan_of_the_paper_reports_291_jobs() {
    let out = sweep()
        .args(["plan", "sweeps/paper.json", "--no-calibrate"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("291 jobs"), "{text}");
    for (rate, seeds) in [("v1", 100), ("v2", 100), ("v3", 80), ("v4", 10), ("v5", 1)] {
        let line = text
            .lines()
            .find(|l| l.starts_with(rate))
            .unwrap_or_else(|| panic!("{rate} missing"));
        assert!(
            line.split_whitespace().nth(3) == Some(&seeds.to_string()),
            "{line}"
        );
    }
    assert!(text.contains("1.3274e12"), "{text}");
}

#[test]
fn plan_calibrates_and_estimates_wall_time() {
    let out = sweep().args(["plan", SMOKE]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("ns per particle-step"), "{text}");
    assert!(text.contains("estimated wall time on"), "{text}");
}

#[test]
fn smoke_runs_then_running_again_runs_nothing_and_pool_size_does_not_matter() {
    let dir = tempfile::tempdir().unwrap();
    let one = temp_db(&dir, "one.sqlite");
    let two = temp_db(&dir, "two.sqlite");
    run_to_completion(&one, &["--jobs", "1"]);
    run_to_completion(&two, &["--jobs", "2"]);
    assert_eq!(
        count(&one, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        8
    );
    assert_eq!(count(&one, "SELECT COUNT(*) FROM job_summaries"), 8);
    let (h1, n1) = samples_hash(&one);
    let (h2, n2) = samples_hash(&two);
    assert!(n1 > 8 * 50, "{n1} samples");
    assert_eq!((h1, n1), (h2, n2));
    // Again: nothing to run, nothing changes.
    let err = run_to_completion(&one, &[]);
    assert!(err.contains("8 already done, 0 to run"), "{err}");
    assert_eq!(samples_hash(&one).0, samples_hash(&two).0);
    // Every job has a summary with positive pressures.
    assert_eq!(
        count(
            &one,
            "SELECT COUNT(*) FROM job_summaries WHERE pressure_end_compression_mpa > 0 AND pressure_end_relaxation_mpa > 0 AND peak_pressure_mpa >= pressure_end_compression_mpa"
        ),
        8
    );
}

#[test]
fn sigkill_mid_job_then_resume_gives_identical_samples() {
    let dir = tempfile::tempdir().unwrap();
    let reference = temp_db(&dir, "reference.sqlite");
    run_to_completion(&reference, &["--jobs", "1"]);

    let db = temp_db(&dir, "killed.sqlite");
    let db_arg = db.to_str().unwrap().to_string();
    let mut child = sweep_child(&["run", SMOKE, "--db", &db_arg, "--checkpoint-every", "0.05"]);
    // Kill after the third committed checkpoint: the longest jobs are mid-run.
    wait_for_lines(&mut stderr_lines(&mut child), "checkpoint ", 3);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let unfinished = count(
        &db,
        "SELECT COUNT(*) FROM jobs j JOIN checkpoints c ON c.job_id = j.id WHERE j.status != 'done' AND c.step > 0",
    );
    assert!(unfinished >= 1, "nothing was mid-job when killed");
    assert!(count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'running'") >= 1);

    let err = run_to_completion(&db, &[]);
    assert!(err.contains("resume "), "{err}");
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        8
    );
    assert_eq!(samples_hash(&db), samples_hash(&reference));
}

/// A checkpoint whose bytes no longer match their checksum is never resumed
/// from: the job starts again, its stored samples discarded in the same
/// transaction, the log, stderr, the job's row and `status` say so, and the
/// campaign's samples are those of an uninterrupted run.
#[test]
fn a_damaged_checkpoint_restarts_its_job_and_the_samples_are_still_right() {
    let dir = tempfile::tempdir().unwrap();
    let reference = temp_db(&dir, "reference.sqlite");
    run_to_completion(&reference, &["--jobs", "2"]);

    let db = temp_db(&dir, "damaged.sqlite");
    let db_arg = db.to_str().unwrap().to_string();
    let mut child = sweep_child(&["run", SMOKE, "--db", &db_arg, "--checkpoint-every", "0.05"]);
    wait_for_lines(&mut stderr_lines(&mut child), "checkpoint ", 3);
    child.kill().unwrap();
    child.wait().unwrap();
    let conn = Connection::open(&db).unwrap();
    let (id, step, mut bytes): (String, i64, Vec<u8>) = conn
        .query_row(
            "SELECT c.job_id, c.step, c.bytes FROM checkpoints c JOIN jobs j ON j.id = c.job_id
             WHERE j.status != 'done' AND c.step > 0 ORDER BY c.step DESC LIMIT 1",
            [],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
        )
        .expect("a job was mid-run when killed");
    let samples_before = count(
        &db,
        &format!("SELECT COUNT(*) FROM samples WHERE job_id = '{id}'"),
    );
    assert!(samples_before > 0);
    for k in [bytes.len() / 3, bytes.len() / 2, bytes.len() - 9] {
        bytes[k] ^= 0x01;
    }
    conn.execute(
        "UPDATE checkpoints SET bytes = ?2 WHERE job_id = ?1",
        rusqlite::params![id, bytes],
    )
    .unwrap();
    drop(conn);

    let err = run_to_completion(&db, &[]);
    assert!(
        err.contains(&format!(
            "its checkpoint at step {step} did not match its checksum"
        )),
        "{err}"
    );
    let log = std::fs::read_to_string(db.with_extension("log")).unwrap();
    assert!(log.contains("did not match its checksum"), "{log}");
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        8
    );
    assert_eq!(
        count(
            &db,
            &format!(
                "SELECT COUNT(*) FROM jobs WHERE id = '{id}' AND integrity LIKE '%restarted%'"
            )
        ),
        1
    );
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE integrity IS NOT NULL"),
        1
    );
    assert_eq!(samples_hash(&db), samples_hash(&reference));
    let status = sweep()
        .args(["status", "--db", db.to_str().unwrap()])
        .output()
        .unwrap();
    let status = String::from_utf8(status.stdout).unwrap();
    assert!(
        status.contains("stored states that did not verify") && status.contains(&id[..12]),
        "{status}"
    );
}

#[test]
fn ctrl_c_checkpoints_and_says_how_to_resume() {
    let dir = tempfile::tempdir().unwrap();
    let reference = temp_db(&dir, "reference.sqlite");
    run_to_completion(&reference, &[]);
    let db = temp_db(&dir, "interrupted.sqlite");
    let db_arg = db.to_str().unwrap().to_string();
    let mut child = sweep_child(&["run", SMOKE, "--db", &db_arg, "--checkpoint-every", "0.05"]);
    let mut stderr = stderr_lines(&mut child);
    let mut lines = wait_for_lines(&mut stderr, "checkpoint ", 2);
    let status = StdCommand::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    lines.extend(stderr.map(|l| l.unwrap()));
    let exit = child.wait().unwrap();
    assert_eq!(exit.code(), Some(130), "{lines:?}");
    let text = lines.join("\n");
    assert!(text.contains("(interrupted)"), "{text}");
    assert!(text.contains("again to resume"), "{text}");
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'running'"),
        0
    );
    run_to_completion(&db, &[]);
    assert_eq!(samples_hash(&db), samples_hash(&reference));
}

#[test]
fn second_writer_is_refused_while_readers_work() {
    let dir = tempfile::tempdir().unwrap();
    let db = temp_db(&dir, "busy.sqlite");
    let db_arg = db.to_str().unwrap().to_string();
    let mut first = sweep_child(&[
        "run",
        SMOKE,
        "--db",
        &db_arg,
        "--checkpoint-every",
        "0.05",
        "--jobs",
        "1",
    ]);
    let mut stderr = stderr_lines(&mut first);
    wait_for_lines(&mut stderr, "checkpoint ", 1);
    // A second writer: refused, and it changes nothing.
    let out = sweep()
        .args(["run", SMOKE, "--db", &db_arg])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("another sweep process (pid") && err.contains("is writing to this database"),
        "{err}"
    );
    // Readers work while the first one writes.
    let out = sweep()
        .args([
            "query",
            "--db",
            &db_arg,
            "SELECT COUNT(*) AS n FROM samples",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = sweep().args(["status", "--db", &db_arg]).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8(out.stdout).unwrap().contains("running"));
    stderr.for_each(drop);
    let code = first.wait().unwrap();
    assert!(code.success());
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        8
    );
}

#[test]
fn query_is_read_only_and_formats() {
    let dir = tempfile::tempdir().unwrap();
    let db = temp_db(&dir, "q.sqlite");
    run_to_completion(&db, &[]);
    let db_arg = db.to_str().unwrap();
    let before = samples_hash(&db);
    let jobs = count(&db, "SELECT COUNT(*) FROM jobs");
    for sql in [
        "DELETE FROM jobs",
        "UPDATE samples SET pressure_mpa = 0",
        "DROP TABLE samples",
        "CREATE TABLE x (a)",
        "PRAGMA query_only = OFF; DELETE FROM jobs",
        "ATTACH DATABASE 'other.sqlite' AS o",
    ] {
        let out = sweep()
            .args(["query", "--db", db_arg, sql])
            .output()
            .unwrap();
        assert!(!out.status.success(), "{sql} was accepted");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(
            err.contains("readonly")
                || err.contains("Multiple statements")
                || err.contains("unable to open"),
            "{sql}: {err}"
        );
    }
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), jobs);
    assert_eq!(samples_hash(&db), before);

    let sql = "SELECT rate, COUNT(*) AS n FROM densification GROUP BY rate ORDER BY rate";
    let csv = sweep()
        .args(["query", "--db", db_arg, "--format", "csv", sql])
        .output()
        .unwrap();
    let csv = String::from_utf8(csv.stdout).unwrap();
    assert!(csv.starts_with("rate,n\ns1,"), "{csv}");
    let json = sweep()
        .args(["query", "--db", db_arg, "--format", "json", sql])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 4);
    assert!(v[0]["n"].as_i64().unwrap() > 10);
    let table = sweep()
        .args(["query", "--db", db_arg, sql])
        .output()
        .unwrap();
    let table = String::from_utf8(table.stdout).unwrap();
    assert!(table.contains("(4 rows)"), "{table}");
}

#[test]
fn failures_are_isolated_listed_and_retried() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("failing.json");
    // ε = 5e−3 per step squeezes faster than anything can rearrange: the
    // overlap limit stops those jobs; the other rate must not notice.
    std::fs::write(
        &spec,
        r#"{"name": "failing", "particles": 100,
            "protocol": {"pre_relax_ns": 0.05, "post_relax_ns": 0.05, "target_density": 0.9},
            "rates": [{"name": "ok", "strain_per_step": 1e-4, "seeds": 2},
                      {"name": "boom", "strain_per_step": 5e-3, "seeds": [7]}]}"#,
    )
    .unwrap();
    let db = dir.path().join("f.sqlite");
    let args = ["run", spec.to_str().unwrap(), "--db", db.to_str().unwrap()];
    let out = sweep().args(args).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(3),
        "some jobs failed: exit status 3"
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("FAILED boom seed 7") && err.contains("instability"),
        "{err}"
    );
    assert!(err.contains("--retry-failed"), "{err}");
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        2
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE status = 'failed' AND error LIKE '%overlap%'"
        ),
        1
    );

    let status = sweep()
        .args(["status", "--db", db.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8(status.stdout).unwrap();
    assert!(
        text.contains("failures:") && text.contains("boom seed 7"),
        "{text}"
    );

    // Without --retry-failed the failure is skipped (and still reported).
    let out = sweep().args(args).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains("1 failed skipped"));
    assert_eq!(
        count(&db, "SELECT attempts FROM jobs WHERE status = 'failed'"),
        1
    );
    // With it, the job runs again (and fails again, deterministically).
    let out = sweep().args(args).arg("--retry-failed").output().unwrap();
    assert!(!out.status.success());
    assert_eq!(
        count(&db, "SELECT attempts FROM jobs WHERE status = 'failed'"),
        2
    );
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        2
    );
}

#[test]
fn job_identity_follows_parameters_only() {
    use sweep::sweep::Campaign;
    let a = Campaign::load(Path::new(SMOKE)).unwrap();
    let b = Campaign::load(Path::new(SMOKE)).unwrap();
    let ids = |c: &Campaign| c.jobs.iter().map(|j| j.id.clone()).collect::<Vec<_>>();
    assert_eq!(ids(&a), ids(&b));
    let unique: std::collections::BTreeSet<_> = ids(&a).into_iter().collect();
    assert_eq!(unique.len(), a.jobs.len());

    // A changed parameter gives new ids for every job; the old results stay.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(SMOKE).unwrap();
    let changed = text.replace("\"post_relax_ns\": 0.5", "\"post_relax_ns\": 0.4");
    assert_ne!(text, changed);
    let spec = dir.path().join("smoke.json");
    std::fs::write(&spec, &changed).unwrap();
    let c = Campaign::load(&spec).unwrap();
    assert!(ids(&c).iter().all(|id| !unique.contains(id)));
    // Only the rate name or a renamed file: same jobs.
    let renamed = text.replace("\"name\": \"smoke\"", "\"name\": \"smoke-copy\"");
    let spec2 = dir.path().join("other.json");
    std::fs::write(&spec2, renamed).unwrap();
    assert_eq!(ids(&Campaign::load(&spec2).unwrap()), ids(&a));

    let db = dir.path().join("ids.sqlite");
    run_to_completion(&db, &[]);
    let before = samples_hash(&db);
    let out = sweep()
        .args(["run", spec.to_str().unwrap(), "--db", db.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        16
    );
    assert_eq!(count(&db, "SELECT COUNT(*) FROM campaigns"), 2);
    // The first campaign's samples are untouched.
    let conn = Connection::open(&db).unwrap();
    let old: i64 = conn
        .query_row(
            "SELECT COUNT(*) FROM samples WHERE job_id IN (SELECT job_id FROM campaign_jobs WHERE campaign_id = 1)",
            [],
            |r| r.get(0),
        )
        .unwrap();
    assert_eq!(old as usize, before.1);
}

#[test]
fn migrations_are_valid() {
    sweep::store::migrations().validate().unwrap();
}

#[test]
fn the_eta_follows_the_jobs_that_can_run_in_parallel() {
    use sweep::runner::estimate::makespan;
    // One long job left: two workers do not halve it (issue 14's v5 case:
    // 68 minutes left, not 34).
    assert_eq!(makespan(&[68.0], 2), 68.0);
    // Longest first on two workers: 3 | 3, then 2, 2, 2 → 7 (the best is 6;
    // LPT stays within 4/3 of it), never below the longest job or the mean load.
    let jobs = [2.0, 3.0, 2.0, 3.0, 2.0];
    let m = makespan(&jobs, 2);
    assert_eq!(m, 7.0);
    assert!(m >= 3.0 && m >= jobs.iter().sum::<f64>() / 2.0 && m <= 6.0 * 4.0 / 3.0);
    // More workers than jobs: the longest job.
    assert_eq!(makespan(&jobs, 8), 3.0);
}
