//! Spec axes and variants end to end, with the real binary on real specs and
//! databases: axis errors, a campaign extended by one axis value, `sweep
//! compare` verdicts, and adaptive ensembles across SIGKILL and resume.

use std::path::{Path, PathBuf};

use crate::common::cli::{
    count, fails, samples_hash, stderr_lines, succeeds, sweep_child, wait_for_lines,
};
use rusqlite::Connection;

/// A spec of short jobs (N = 120, every phase, seconds in all) with `extra`
/// fields (axes, compare) and the given rates.
fn spec(name: &str, extra: &str, rates: &str) -> String {
    format!(
        r#"{{
  "name": "{name}",
  "particles": 120,
  "protocol": {{
    "pre_relax_ns": 0.2,
    "post_relax_ns": 0.5,
    "sampling": {{ "pre_relax_interval_ns": 0.02, "density_step": 0.005, "post_relax_first_ns": 0.002, "post_relax_per_decade": 10 }}
  }},
  {extra}
  "rates": {rates}
}}"#
    )
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

/// `sweep plan --no-calibrate` on a spec: it must fail with every fragment.
fn refused(text: &str, expected: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "axes.json", text);
    let err = fails(&["plan", "--no-calibrate", path.to_str().unwrap()]);
    assert!(err.contains("axes.json"), "no file name in: {err}");
    for e in expected {
        assert!(err.contains(e), "missing {e:?} in: {err}");
    }
}

const ONE_RATE: &str = r#"[{ "name": "s1", "strain_per_step": 1e-4, "seeds": 2 }]"#;

#[test]
fn axis_errors_name_the_axis_and_what_was_expected() {
    refused(
        &spec("t", r#""axes": { "protocol.dt": [0.01, 0.02] },"#, ONE_RATE),
        &[
            "axes[\"protocol.dt\"]",
            "unknown parameter path",
            "protocol.dt_factor",
        ],
    );
    refused(
        &spec(
            "t",
            r#""axes": { "protocol.dt_factor": [0.02, -1] },"#,
            ONE_RATE,
        ),
        &["axes[\"protocol.dt_factor\"][1]", "(0, 10]", "-1"],
    );
    refused(
        &spec("t", r#""axes": { "particles": [100, "120"] },"#, ONE_RATE),
        &["axes[\"particles\"][1]", "a whole number", "\"120\""],
    );
    refused(
        &spec("t", r#""axes": { "protocol.skin_d": [] },"#, ONE_RATE),
        &["axes[\"protocol.skin_d\"]", "at least one value"],
    );
    refused(
        &spec(
            "t",
            r#""axes": { "zip": { "particles": [100, 200], "protocol.skin_d": [0.05] } },"#,
            ONE_RATE,
        ),
        &["axes.zip[\"protocol.skin_d\"]", "as many values"],
    );
    refused(
        &spec("t", r#""axes": { "model.laws.bonds": [true] },"#, ONE_RATE),
        &["is a group", "model.laws.bonds.enabled"],
    );
    refused(
        &spec(
            "t",
            r#""axes": [{}, { "model.material.poisson_ratio": [0.7] }],"#,
            ONE_RATE,
        ),
        &["axes[1][\"model.material.poisson_ratio\"][0]", "(-1, 0.5)"],
    );
}

#[test]
fn a_dt_axis_with_rates_per_step_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "dt.json",
        &spec(
            "t",
            r#""axes": { "protocol.dt_factor": [0.04, 0.08] },"#,
            ONE_RATE,
        ),
    );
    let (text, err) = succeeds(&["plan", "--no-calibrate", path.to_str().unwrap()]);
    assert!(
        err.contains("warning") && err.contains("strain_rate_per_s"),
        "{err}"
    );
    assert!(text.contains("4 jobs in 2 variants"), "{text}");
    assert!(text.contains("dt_factor=0.08"), "{text}");
}

#[test]
fn extending_an_axis_runs_only_the_new_variant_and_counts_shared_jobs_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("ext.sqlite");
    let db_arg = db.to_str().unwrap();
    let path = write(
        dir.path(),
        "ext.json",
        &spec(
            "ext",
            r#""axes": { "protocol.skin_d": [0.05, 0.1] },"#,
            ONE_RATE,
        ),
    );
    let spec_arg = path.to_str().unwrap();
    succeeds(&["run", spec_arg, "--db", db_arg]);
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), 4);
    write(
        dir.path(),
        "ext.json",
        &spec(
            "ext",
            r#""axes": { "protocol.skin_d": [0.05, 0.1, 0.2] },"#,
            ONE_RATE,
        ),
    );
    let (_, err) = succeeds(&["run", spec_arg, "--db", db_arg]);
    assert!(err.contains("6 jobs, 4 already done, 2 to run"), "{err}");
    assert!(err.contains("[skin_d=0.2] s1 seed 1"), "{err}");
    assert_eq!(count(&db, "SELECT COUNT(*) FROM jobs"), 6);
    // Two revisions of the campaign share four jobs: each view counts every
    // job once, and under its variant.
    assert_eq!(count(&db, "SELECT COUNT(*) FROM campaigns"), 2);
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) - COUNT(DISTINCT job_id || '/' || step) FROM relaxation"
        ),
        0
    );
    assert_eq!(
        count(&db, "SELECT COUNT(DISTINCT job_id) FROM relaxation"),
        6
    );
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(DISTINCT variant) FROM densification WHERE campaign = 'ext'"
        ),
        3
    );
    assert_eq!(
        count(&db, "SELECT SUM(jobs) FROM progress WHERE campaign = 'ext'"),
        6
    );
    let (text, _) = succeeds(&["status", "--db", db_arg]);
    assert!(text.contains("6 jobs in 3 variants"), "{text}");
    assert!(text.contains("1 earlier revision"), "{text}");
    assert!(text.contains("skin_d=0.2"), "{text}");
    // The analysis runs per variant; --variant selects one, and an unknown
    // one is an error that lists the valid labels.
    let (text, _) = succeeds(&["analyze", "--db", db_arg, "--bootstrap", "0"]);
    assert_eq!(text.matches("=== variant ").count(), 3, "{text}");
    assert_eq!(
        count(&db, "SELECT COUNT(DISTINCT variant) FROM analysis_reports"),
        3
    );
    let err = fails(&["analyze", "--db", db_arg, "--variant", "skin_d=0.3"]);
    assert!(
        err.contains("no variant \"skin_d=0.3\" (variants: skin_d=0.05, skin_d=0.1, skin_d=0.2)"),
        "{err}"
    );
}

#[test]
fn compare_finds_the_skin_equivalent_and_friction_different() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("cmp.sqlite");
    let db_arg = db.to_str().unwrap();
    let figures = dir.path().join("figures");
    let path = write(
        dir.path(),
        "cmp.json",
        &spec(
            "cmp",
            r#""axes": [{}, { "protocol.skin_d": [0.1] }, { "model.laws.friction.enabled": [false] }],
  "compare": { "tolerances": { "p_0.95": 0.1 } },"#,
            r#"[{ "name": "s1", "strain_per_step": 1e-5, "seeds": 8 }]"#,
        ),
    );
    succeeds(&["run", path.to_str().unwrap(), "--db", db_arg]);
    let (text, _) = succeeds(&[
        "compare",
        "--db",
        db_arg,
        "--bootstrap",
        "20",
        "--out",
        figures.to_str().unwrap(),
    ]);
    assert!(
        text.contains("reference base (first value of every axis)"),
        "{text}"
    );
    let verdict = |variant: &str| -> String {
        Connection::open(&db)
            .unwrap()
            .query_row(
                "SELECT verdict FROM comparisons WHERE variant = ?1 AND observable = 'p_0.95'",
                [variant],
                |r| r.get(0),
            )
            .unwrap()
    };
    assert_eq!(verdict("skin_d=0.1"), "equivalent", "{text}");
    assert_eq!(verdict("friction=false"), "different", "{text}");
    // The skin changes results only in the last bits, so its jobs cost the
    // same particle-steps; friction off halves the pressure.
    let rel: f64 = Connection::open(&db)
        .unwrap()
        .query_row(
            "SELECT relative_difference FROM comparisons WHERE variant = 'friction=false' AND observable = 'p_0.95'",
            [],
            |r| r.get(0),
        )
        .unwrap();
    assert!(rel < -0.2, "{rel}");
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM variant_costs WHERE speedup > 0"),
        3
    );
    assert!(figures.join("pareto_p_0.95.png").exists());
}

/// The seeds a campaign ran for its rate `rate`, and the standard error of
/// p_0.95 over the first k of them, for each k.
fn adaptive_seeds(db: &Path) -> Vec<u64> {
    let conn = Connection::open(db).unwrap();
    let mut st = conn
        .prepare("SELECT j.seed FROM jobs j ORDER BY j.seed")
        .unwrap();
    st.query_map([], |r| r.get::<_, i64>(0))
        .unwrap()
        .map(|s| s.unwrap() as u64)
        .collect()
}

#[test]
fn adaptive_seeds_stop_at_the_target_and_survive_sigkill() {
    let dir = tempfile::tempdir().unwrap();
    // A target between the SE of 3 seeds and that of 21 (the spread of p_0.95
    // at N = 120 and ε = 1e-4 is about 200 MPa): the rule must add batches,
    // then stop.
    let text = spec(
        "adaptive",
        "",
        r#"[{ "name": "s1", "strain_per_step": 1e-4,
              "seeds": { "until_sem_mpa": 70, "observable": "p_0.95", "min": 3, "batch": 2, "max": 21 } }]"#,
    );
    let path = write(dir.path(), "adaptive.json", &text);
    let spec_arg = path.to_str().unwrap();
    let reference = dir.path().join("reference.sqlite");
    let (_, err) = succeeds(&[
        "run",
        spec_arg,
        "--db",
        reference.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    let seeds = adaptive_seeds(&reference);
    let n = seeds.len() as u64;
    assert_eq!(seeds, (1..=n).collect::<Vec<_>>());
    assert!(n > 3 && n < 21, "the rule did not act: {n} seeds; {err}");
    assert_eq!((n - 3) % 2, 0, "not in batches of 2: {n}");
    let (status, _) = succeeds(&["status", "--db", reference.to_str().unwrap()]);
    assert!(
        status.contains(&format!("target reached at {n} seeds")),
        "{status}"
    );
    // The rule, checked against the stored results: the SE over every batch
    // before the last was above the target, the last one's at or under it.
    let conn = Connection::open(&reference).unwrap();
    let p95: Vec<f64> = (1..=n)
        .map(|seed| {
            let rows: Vec<(f64, f64)> = conn
                .prepare(
                    "SELECT density, pressure_mpa FROM samples s JOIN jobs j ON j.id = s.job_id
                     WHERE j.seed = ?1 AND s.phase = 'compression' ORDER BY s.step DESC LIMIT 2",
                )
                .unwrap()
                .query_map([seed as i64], |r| Ok((r.get(0)?, r.get(1)?)))
                .unwrap()
                .map(|r| r.unwrap())
                .collect();
            // Linear extrapolation of the last two blocks to ρ = 0.95.
            let (b, a) = (rows[0], rows[1]);
            b.1 + (0.95 - b.0) * (b.1 - a.1) / (b.0 - a.0)
        })
        .collect();
    let sem = |k: usize| {
        let m = p95[..k].iter().sum::<f64>() / k as f64;
        let var = p95[..k].iter().map(|x| (x - m).powi(2)).sum::<f64>() / (k - 1) as f64;
        (var / k as f64).sqrt()
    };
    let mut k = 3;
    while (k as u64) < n {
        assert!(sem(k) > 70.0, "should have stopped at {k}: {}", sem(k));
        k += 2;
    }
    assert!(sem(n as usize) <= 70.0, "{}", sem(n as usize));

    // Killed with SIGKILL once the rule has added a batch, then resumed on one
    // worker: the same seeds and the same samples.
    let db = dir.path().join("killed.sqlite");
    let db_arg = db.to_str().unwrap().to_string();
    let mut child = sweep_child(&[
        "run",
        spec_arg,
        "--db",
        &db_arg,
        "--jobs",
        "1",
        "--checkpoint-every",
        "0.05",
    ]);
    let mut lines = stderr_lines(&mut child);
    wait_for_lines(&mut lines, "s1: adaptive seeds", 1);
    wait_for_lines(&mut lines, "checkpoint ", 1);
    child.kill().unwrap();
    child.wait().unwrap();
    let before = adaptive_seeds(&db).len() as u64;
    assert!(before > 3 && before <= n, "{before}");
    succeeds(&["run", spec_arg, "--db", &db_arg, "--jobs", "1"]);
    assert_eq!(adaptive_seeds(&db), seeds);
    assert_eq!(samples_hash(&db), samples_hash(&reference));
}

/// Every command that takes `--campaign` says the same of one the database
/// does not hold (`cli::campaign_not_found`): the database, the name, and
/// the campaigns it does hold.
#[test]
fn every_command_says_the_same_of_a_campaign_it_does_not_hold() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("one.sqlite");
    let db_arg = db.to_str().unwrap();
    let path = write(
        dir.path(),
        "one.json",
        &spec(
            "one",
            "",
            r#"[{ "name": "s1", "strain_per_step": 1e-4, "seeds": 1 }]"#,
        ),
    );
    succeeds(&["run", path.to_str().unwrap(), "--db", db_arg]);
    let expected = format!("{db_arg}: --campaign: no campaign named \"nope\" (campaigns: one)");
    for command in ["analyze", "compare", "plot", "report", "verify"] {
        let err = fails(&[command, "--db", db_arg, "--campaign", "nope"]);
        assert!(err.contains(&expected), "sweep {command}: {err}");
    }
}
