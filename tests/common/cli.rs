//! Helpers of the tests that drive the real `sweep` binary on real databases.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command as StdCommand, Stdio};

use assert_cmd::Command;
use rusqlite::Connection;

pub fn sweep() -> Command {
    Command::cargo_bin("sweep").unwrap()
}

pub fn sweep_child(args: &[&str]) -> Child {
    StdCommand::new(assert_cmd::cargo::cargo_bin("sweep"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

pub type StderrLines = std::io::Lines<BufReader<std::process::ChildStderr>>;

/// The child's stderr, line by line.
pub fn stderr_lines(child: &mut Child) -> StderrLines {
    BufReader::new(child.stderr.take().unwrap()).lines()
}

/// Read stderr until `count` lines starting with `prefix` were seen.
pub fn wait_for_lines(stderr: &mut StderrLines, prefix: &str, count: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut seen = 0;
    for line in stderr.by_ref() {
        let line = line.unwrap();
        if line.starts_with(prefix) {
            seen += 1;
        }
        lines.push(line);
        if seen >= count {
            break;
        }
    }
    assert!(seen >= count, "child ended early: {lines:?}");
    lines
}

/// BLAKE3 of every column of every sample, in (job, step) order, floats by bits.
pub fn samples_hash(db: &Path) -> (String, usize) {
    let conn = Connection::open(db).unwrap();
    let mut st = conn
        .prepare("SELECT * FROM samples ORDER BY job_id, step")
        .unwrap();
    let columns = st.column_count();
    let mut rows = st.query([]).unwrap();
    let mut h = blake3::Hasher::new();
    let mut n = 0;
    while let Some(r) = rows.next().unwrap() {
        for k in 0..columns {
            match r.get_ref(k).unwrap() {
                rusqlite::types::ValueRef::Real(f) => h.update(&f.to_bits().to_le_bytes()),
                rusqlite::types::ValueRef::Integer(i) => h.update(&i.to_le_bytes()),
                rusqlite::types::ValueRef::Text(t) => h.update(t),
                other => panic!("unexpected {other:?}"),
            };
        }
        n += 1;
    }
    (h.finalize().to_hex().to_string(), n)
}

pub fn count(db: &Path, sql: &str) -> i64 {
    Connection::open(db)
        .unwrap()
        .query_row(sql, [], |r| r.get(0))
        .unwrap()
}

/// Run `sweep ARGS`, require success, and return (stdout, stderr).
pub fn succeeds(args: &[&str]) -> (String, String) {
    let out = sweep().args(args).output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    );
    assert!(out.status.success(), "sweep {args:?} failed: {stderr}");
    (stdout, stderr)
}

/// Run `sweep ARGS`, require failure, and return stderr.
pub fn fails(args: &[&str]) -> String {
    let out = sweep().args(args).output().unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(!out.status.success(), "sweep {args:?} succeeded");
    stderr
}
