//! What a user hits, with the real binary on real files: closed pipes never
//! kill a campaign uncleanly, status knows an interrupted campaign from a
//! running one, errors speak the user's terms, and every campaign leaves a
//! trail (a log file with timestamps, provenance in the database).

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Command as StdCommand, Stdio};

use crate::common::cli::{count, fails, stderr_lines, succeeds, sweep_child, wait_for_lines};
use rusqlite::Connection;

const SMOKE: &str = "sweeps/smoke.json";

fn bin() -> StdCommand {
    StdCommand::new(assert_cmd::cargo::cargo_bin("sweep"))
}

fn smoke_db(dir: &Path) -> String {
    let db = dir.join("smoke.sqlite");
    let db = db.to_str().unwrap().to_string();
    succeeds(&["run", SMOKE, "--db", &db]);
    db
}

#[test]
fn a_closed_pipe_never_kills_a_campaign_or_a_query() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("pipe.sqlite");
    // `sweep run SPEC 2>&1 | head -1`: read one line, close the pipe.
    let mut child = bin()
        .args(["run", SMOKE, "--db", db.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("smoke"), "{first}");
    // The reader is dropped here: every later write to stderr fails.
    let status = child.wait().unwrap();
    assert!(status.success(), "run died of its closed pipe: {status:?}");
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        8
    );
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'running'"),
        0
    );
    // `sweep query … | head -1`: quiet, and a success.
    let mut child = bin()
        .args([
            "query",
            "--db",
            db.to_str().unwrap(),
            "--format",
            "csv",
            "SELECT * FROM samples",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut head)
        .unwrap();
    assert!(head.starts_with("job_id,step"), "{head}");
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?}: {err}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn status_after_sigkill_says_interrupted_and_how_to_resume() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("killed.sqlite");
    let db_arg = db.to_str().unwrap().to_string();
    let mut child = sweep_child(&["run", SMOKE, "--db", &db_arg, "--checkpoint-every", "0.05"]);
    wait_for_lines(&mut stderr_lines(&mut child), "checkpoint ", 2);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'running'") >= 1);
    let (text, _) = succeeds(&["status", "--db", &db_arg]);
    assert!(text.contains("interrupted:"), "{text}");
    assert!(
        text.contains(&format!("sweep run {SMOKE} --db {db_arg}")),
        "{text}"
    );
    assert!(text.contains("once resumed"), "{text}");
    assert!(!text.contains("running: `sweep run`"), "{text}");
}

/// Run `sweep ARGS` in the crate's folder; (success, stdout, stderr).
fn run(args: &[&str]) -> (bool, String, String) {
    let out = bin().args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn errors_speak_the_users_terms() {
    let dir = tempfile::tempdir().unwrap();
    let db = smoke_db(dir.path());
    // The documented form of --window is accepted.
    let (ok, _, err) = run(&[
        "analyze",
        "--db",
        &db,
        "--window",
        "0.75,0.95",
        "--bootstrap",
        "0",
    ]);
    assert!(ok, "{err}");
    // An unknown name is an error that lists the valid ones.
    let err = fails(&["analyze", "--db", &db, "--reference", "zz"]);
    assert!(
        err.contains("no rate \"zz\"") && err.contains("s1, s2, s3, s4"),
        "{err}"
    );
    let err = fails(&["plot", "--db", &db, "--rate", "zz"]);
    assert!(
        err.contains("no rate \"zz\"") && err.contains("s1"),
        "{err}"
    );
    // Writing through query says that query is read-only by design.
    let err = fails(&["query", "--db", &db, "DELETE FROM samples"]);
    assert!(
        err.contains("read-only by design") && err.contains(&db),
        "{err}"
    );
    // A file that is not a database is named.
    let junk = dir.path().join("junk.sqlite");
    std::fs::write(&junk, "not a database at all, just some text").unwrap();
    let err = fails(&["query", "--db", junk.to_str().unwrap(), "SELECT 1"]);
    assert!(err.contains("junk.sqlite"), "{err}");
    // --out naming a file.
    let file = dir.path().join("figures");
    std::fs::write(&file, "").unwrap();
    let err = fails(&["plot", "--db", &db, "--out", file.to_str().unwrap()]);
    assert!(err.contains("is not a directory"), "{err}");
    // `-` is standard output.
    let (ok, out, err) = run(&["structure", "--particles", "10", "--out", "-"]);
    assert!(ok, "{err}");
    assert!(
        out.contains("10 atoms") && !Path::new("-").exists(),
        "{out}"
    );
    // A negative count is a value to reject, not an unknown option.
    let err = fails(&["simulate", "--rate", "v1", "--particles", "-5"]);
    assert!(
        err.contains("must be a whole number >= 0, got \"-5\""),
        "{err}"
    );
}

#[test]
fn spec_values_of_the_wrong_kind_are_explained_in_spec_terms() {
    let dir = tempfile::tempdir().unwrap();
    for (body, expected) in [
        (
            r#""particles": 120, "rates": [{"name": "v1", "strain_per_step": 1e-5, "seeds": -2}]"#,
            "must be a count of seeds (a whole number from 1)",
        ),
        (
            r#""particles": "120", "rates": [{"name": "v1", "strain_per_step": 1e-5, "seeds": 2}]"#,
            "particles: must be a whole number >= 0, got string \"120\"",
        ),
        (
            r#""particles": 120, "rates": [{"name": "v1", "strain_per_step": 1e-5, "seeds": {"until_sem_mpa": 5, "observable": "p_0.97", "min": 4, "max": 9}}]"#,
            "rates[0].seeds.observable: must be a per-job observable",
        ),
    ] {
        let path = dir.path().join("t.json");
        std::fs::write(&path, format!(r#"{{"name": "t", {body}}}"#)).unwrap();
        let err = fails(&["plan", "--no-calibrate", path.to_str().unwrap()]);
        assert!(err.contains(expected), "{body}: {err}");
        assert!(!err.contains("untagged") && !err.contains("usize"), "{err}");
    }
}

#[test]
fn query_json_keeps_the_select_order() {
    let dir = tempfile::tempdir().unwrap();
    let db = smoke_db(dir.path());
    let (out, _) = succeeds(&[
        "query",
        "--db",
        &db,
        "--format",
        "json",
        "SELECT 2 AS zeta, 1 AS alpha, 'x' AS mid",
    ]);
    let (z, a, m) = (
        out.find("\"zeta\"").unwrap(),
        out.find("\"alpha\"").unwrap(),
        out.find("\"mid\"").unwrap(),
    );
    assert!(z < a && a < m, "{out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v[0]["alpha"], 1);
}

#[test]
fn an_interrupted_and_resumed_campaign_leaves_a_log_and_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("trail.sqlite");
    let db_arg = db.to_str().unwrap().to_string();
    let mut child = sweep_child(&["run", SMOKE, "--db", &db_arg, "--checkpoint-every", "0.05"]);
    wait_for_lines(&mut stderr_lines(&mut child), "checkpoint ", 2);
    let interrupted = StdCommand::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(interrupted.success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    succeeds(&["run", SMOKE, "--db", &db_arg]);
    succeeds(&["analyze", "--db", &db_arg, "--bootstrap", "0"]);
    let log = std::fs::read_to_string(dir.path().join("trail.log")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    // Every line is stamped: 2026-12-16T18:04:05.123Z
    for l in &lines {
        assert!(
            l.len() > 25 && &l[4..5] == "-" && &l[10..11] == "T" && &l[23..25] == "Z ",
            "{l}"
        );
    }
    let with = |s: &str| lines.iter().filter(|l| l.contains(s)).count();
    // Lines whose message (after the stamp) starts with `s`.
    let starting = |s: &str| lines.iter().filter(|l| l[25..].starts_with(s)).count();
    assert_eq!(with("invocation: "), 3, "{log}");
    assert!(
        with("| sweep ") >= 3 && with("| host ") >= 3 && with("| pool ") >= 3,
        "{log}"
    );
    assert!(with("(interrupted)") >= 1, "{log}");
    assert!(with("stopped: run `sweep run") == 1, "{log}");
    assert!(starting("resume ") >= 1, "{log}");
    assert!(starting("checkpoint ") >= 2, "{log}");
    assert_eq!(starting("done "), 8, "{log}");
    assert!(with("(stored the analysis)") == 1, "{log}");
    // Provenance in the database.
    let conn = Connection::open(&db).unwrap();
    let build: String = conn
        .query_row("SELECT build_id FROM campaigns", [], |r| r.get(0))
        .unwrap();
    assert!(
        build.starts_with("git ") || build.starts_with("unknown"),
        "{build}"
    );
    let commands: Vec<String> = conn
        .prepare("SELECT command FROM invocations ORDER BY id")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(commands, ["run", "run", "analyze"]);
    let pools: Vec<i64> = conn
        .prepare("SELECT pool FROM invocations WHERE command = 'run'")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    assert!(pools.iter().all(|&p| p >= 1), "{pools:?}");
    // The analysis options as used, defaults resolved, not nulls.
    let options: String = conn
        .query_row("SELECT options_json FROM analysis_reports", [], |r| {
            r.get(0)
        })
        .unwrap();
    let options: serde_json::Value = serde_json::from_str(&options).unwrap();
    assert!(options["reference"].is_string(), "{options}");
    let window = options["window"].as_array().expect("a window");
    assert_eq!(window.len(), 2, "{options}");
    assert!(window[0].as_f64().unwrap() < window[1].as_f64().unwrap());
    assert_eq!(options["bootstrap"], 0, "{options}");
}
