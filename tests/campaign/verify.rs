//! `sweep verify` (issue 31): what the database holds is checked against
//! what was computed. Faults are injected by the test: a sample edited by
//! hand, a replay of every job, a truncated file.

use crate::common::cli::{count, sweep};
use rusqlite::Connection;

fn verify(args: &[&str]) -> (Option<i32>, String, String) {
    let out = sweep().arg("verify").args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn verify_replays_the_smoke_campaign_and_names_the_job_whose_sample_was_edited() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("smoke.sqlite");
    let db_s = db.to_str().unwrap();
    crate::common::cli::succeeds(&["run", "sweeps/smoke.json", "--db", db_s]);
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM jobs WHERE status = 'done' AND samples_hash IS NOT NULL"
        ),
        8
    );

    let (code, out, err) = verify(&["--db", db_s, "--replay-all"]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert_eq!(out.matches("identical, bit for bit").count(), 8, "{out}");
    assert!(out.contains("verify: everything holds"), "{out}");
    assert!(out.contains("finished jobs: 8 checked"), "{out}");
    // Stored, and shown by sweep report.
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM verifications WHERE verdict = 'everything holds'
             AND checked LIKE '%replay 8%' AND problems = 0"
        ),
        1
    );
    let page = dir.path().join("report.html");
    crate::common::cli::succeeds(&["report", "--db", db_s, "--out", page.to_str().unwrap()]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("Verifications (sweep verify)") && html.contains("everything holds"),
        "no verification in the report"
    );

    // One pressure of one job, changed in its last bit.
    let conn = Connection::open(&db).unwrap();
    let (job, step, p): (String, i64, f64) = conn
        .query_row(
            "SELECT job_id, step, pressure_mpa FROM samples WHERE phase = 'compression'
             ORDER BY job_id DESC, step LIMIT 1 OFFSET 5",
            [],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
        )
        .unwrap();
    conn.execute(
        "UPDATE samples SET pressure_mpa = ?3 WHERE job_id = ?1 AND step = ?2",
        rusqlite::params![job, step, f64::from_bits(p.to_bits() ^ 1)],
    )
    .unwrap();
    drop(conn);

    let (code, out, _) = verify(&["--db", db_s]);
    assert_eq!(code, Some(1), "{out}");
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM verifications WHERE problems = 1 AND verdict LIKE 'FAILED%'"
        ),
        1
    );
    assert!(
        out.contains(&format!("job {job}: its samples do not match the hash")),
        "{out}"
    );
    assert_eq!(out.matches("do not match the hash").count(), 2, "{out}"); // the finding and the verdict
    let (code, out, _) = verify(&["--db", db_s, "--replay-all", "--jobs", "2"]);
    assert_eq!(code, Some(1), "{out}");
    assert_eq!(out.matches("identical, bit for bit").count(), 7, "{out}");
    assert!(
        out.contains(&format!("job {job}: DIFFERS from the stored samples")),
        "{out}"
    );
    // A seeded choice: the same jobs for the same seed.
    let (_, a, _) = verify(&["--db", db_s, "--replay", "3", "--seed", "7"]);
    let (_, b, _) = verify(&["--db", db_s, "--replay", "3", "--seed", "7"]);
    let replayed = |s: &str| -> Vec<String> {
        s.lines()
            .filter(|l| l.contains(": identical, bit for bit") || l.contains(": DIFFERS from"))
            .map(|l| l.split_whitespace().nth(1).unwrap().to_string())
            .collect()
    };
    assert_eq!(replayed(&a).len(), 3, "{a}");
    assert_eq!(replayed(&a), replayed(&b));

    // A truncated copy of the file: a clear error that names it.
    let bytes = std::fs::read(&db).unwrap();
    let cut = dir.path().join("cut.sqlite");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let (code, out, err) = verify(&["--db", cut.to_str().unwrap()]);
    assert_ne!(code, Some(0), "{out}{err}");
    assert!(
        err.contains("cut.sqlite") || out.contains("cut.sqlite") && out.contains("FAILED"),
        "{out}{err}"
    );
}

/// Two databases of the same campaign agree job by job; an edited sample is
/// a disagreement naming its job; jobs only one side has are listed.
#[test]
fn verify_against_another_database_lists_agreements_disagreements_and_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.sqlite"), dir.path().join("b.sqlite"));
    crate::common::cli::succeeds(&["run", "sweeps/smoke.json", "--db", a.to_str().unwrap()]);
    // The other side: half the campaign (two rates), on one worker.
    let mut spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("sweeps/smoke.json").unwrap()).unwrap();
    spec["rates"] = serde_json::Value::Array(spec["rates"].as_array().unwrap()[..2].to_vec());
    spec["analysis"]["reference_rate"] = "s2".into();
    let half = dir.path().join("half.json");
    std::fs::write(&half, spec.to_string()).unwrap();
    crate::common::cli::succeeds(&[
        "run",
        half.to_str().unwrap(),
        "--db",
        b.to_str().unwrap(),
        "--jobs",
        "1",
    ]);
    let (a_s, b_s) = (a.to_str().unwrap(), b.to_str().unwrap());
    let (code, out, err) = verify(&["--db", a_s, "--against", b_s]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(
        out.contains(
            "4 job(s) finished in both: 4 agree bit for bit, 0 disagree; 4 only here, 0 only there"
        ),
        "{out}"
    );
    let conn = Connection::open(&b).unwrap();
    let job: String = conn
        .query_row(
            "SELECT job_id FROM samples ORDER BY job_id LIMIT 1",
            [],
            |r| r.get(0),
        )
        .unwrap();
    conn.execute(
        "UPDATE samples SET density = density * (1 + 1e-15) WHERE job_id = ?1 AND step = (SELECT MAX(step) FROM samples WHERE job_id = ?1)",
        [&job],
    )
    .unwrap();
    drop(conn);
    let (code, out, _) = verify(&["--db", a_s, "--against", b_s]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("3 agree bit for bit, 1 disagree"), "{out}");
    assert!(
        out.contains(&format!("job {job}: its samples differ")),
        "{out}"
    );
}
