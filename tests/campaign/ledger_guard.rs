//! The energy ledger as a guard (issue 32), through the real binary on real
//! databases: a job whose books stop closing is stopped at the first sample
//! that passes `limits.max_ledger_imbalance`, the step and the imbalance in
//! its message; `status`, `analyze`, `compare` and `report` say so; the
//! ensemble statistics leave it out; and a variant holding it is never
//! called equivalent. A stiff dashpot is refused before anything runs.

use std::collections::HashMap;
use std::path::Path;

use crate::common::cli::{count, succeeds, sweep};
use rusqlite::Connection;

const SMOKE: &str = "sweeps/smoke.json";

/// The relative imbalance of every sample of every job, as the engine
/// computes it (W − ΔE − D over the largest of |W|, D and |E|), from the
/// stored zJ columns: (rate, seed) → [(step, relative)], in step order.
fn running_ledgers(db: &Path) -> HashMap<(String, u64), Vec<(u64, f64)>> {
    let conn = Connection::open(db).unwrap();
    let mut st = conn
        .prepare(
            "SELECT cj.rate, j.seed, s.step, s.imbalance_zj / MAX(ABS(s.work_zj),
                    s.viscous_zj + s.slip_zj + s.breakage_zj,
                    ABS(s.held_kinetic_zj + s.held_normal_zj + s.held_tangential_zj
                        + s.held_bond_zj + s.held_hamaker_zj))
             FROM samples s JOIN jobs j ON j.id = s.job_id
             JOIN campaign_jobs cj ON cj.job_id = j.id
             ORDER BY cj.rate, j.seed, s.step",
        )
        .unwrap();
    let mut out: HashMap<(String, u64), Vec<(u64, f64)>> = HashMap::new();
    let rows = st
        .query_map([], |r| {
            Ok((
                r.get::<_, String>(0)?,
                r.get::<_, i64>(1)?,
                r.get::<_, i64>(2)?,
                r.get::<_, f64>(3)?,
            ))
        })
        .unwrap();
    for row in rows {
        let (rate, seed, step, rel) = row.unwrap();
        out.entry((rate, seed as u64))
            .or_default()
            .push((step as u64, rel));
    }
    out
}

/// The job of a guarded campaign that its guard stops, as the reference
/// run's samples say it must stop.
struct Expected {
    /// (rate, seed) of the job.
    job: (String, u64),
    /// The tolerance between its largest running imbalance and the runner-up's.
    tolerance: f64,
    /// The first sample past the tolerance: (step, relative imbalance).
    stop: (u64, f64),
}

/// Run `tree` (the smoke campaign) at the default tolerance into `dir`, and
/// choose a tolerance that exactly one of its jobs passes.
fn expected_stop(dir: &Path, tree: &serde_json::Value) -> Expected {
    let plain = dir.join("smoke3.json");
    std::fs::write(&plain, serde_json::to_string_pretty(tree).unwrap()).unwrap();
    let reference = dir.join("reference.sqlite");
    succeeds(&[
        "run",
        plain.to_str().unwrap(),
        "--db",
        reference.to_str().unwrap(),
    ]);
    let ledgers = running_ledgers(&reference);
    assert_eq!(ledgers.len(), 12);
    let mut worst: Vec<((String, u64), f64)> = ledgers
        .iter()
        .map(|(k, v)| (k.clone(), v.iter().fold(0.0f64, |m, (_, r)| m.max(r.abs()))))
        .collect();
    worst.sort_by(|a, b| b.1.total_cmp(&a.1));
    assert!(
        worst[0].1 < 0.2,
        "an honest smoke job passes the default: {worst:?}"
    );
    // A tolerance between the worst job's largest imbalance and the
    // runner-up's: exactly that job must stop, at its first sample above it.
    let tolerance = (worst[0].1 + worst[1].1) / 2.0;
    assert!(
        worst[0].1 > tolerance * 1.01 && worst[1].1 < tolerance * 0.99,
        "{worst:?}"
    );
    let job = worst[0].0.clone();
    let stop = ledgers[&job]
        .iter()
        .find(|(_, r)| r.abs() > tolerance)
        .copied()
        .unwrap();
    Expected {
        job,
        tolerance,
        stop,
    }
}

#[test]
fn a_job_whose_books_stop_closing_is_stopped_and_every_reader_says_so() {
    let dir = tempfile::tempdir().unwrap();
    // The smoke campaign with three seeds per rate (so that a rate keeps two
    // finished jobs, enough for a verdict, when one fails), at the default
    // tolerance: every job closes its books.
    let mut tree: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(SMOKE).unwrap()).unwrap();
    for rate in tree["rates"].as_array_mut().unwrap() {
        rate["seeds"] = 3.into();
    }
    let expected = expected_stop(dir.path(), &tree);
    let (victim, tolerance) = (&expected.job, expected.tolerance);
    let (stop_step, stop_value) = expected.stop;

    let spec = dir.path().join("guarded.json");
    tree["name"] = "guarded".into();
    tree["axes"] = serde_json::json!([{}, {"protocol.limits.max_ledger_imbalance": [tolerance]}]);
    std::fs::write(&spec, serde_json::to_string_pretty(&tree).unwrap()).unwrap();
    let db = dir.path().join("guarded.sqlite");
    let out = sweep()
        .args(["run", spec.to_str().unwrap(), "--db", db.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "one job failed: {err}");
    let failed: Vec<(String, String, i64, String)> = {
        let conn = Connection::open(&db).unwrap();
        let mut st = conn
            .prepare(
                "SELECT cj.variant, cj.rate, j.seed, j.error FROM jobs j
                 JOIN campaign_jobs cj ON cj.job_id = j.id WHERE j.status = 'failed'",
            )
            .unwrap();
        let rows = st
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
            .unwrap();
        rows.map(Result::unwrap).collect()
    };
    assert_eq!(failed.len(), 1, "{failed:?}");
    let (variant, rate, seed, error) = &failed[0];
    assert!(variant.starts_with("max_ledger_imbalance="), "{variant}");
    assert_eq!((rate.clone(), *seed as u64), victim.clone());
    let expected = format!("instability at step {stop_step} (");
    assert!(
        error.contains(&expected) && error.contains("energy ledger imbalance"),
        "stopped at the first sample above the tolerance ({expected}…, {stop_value:e}): {error}"
    );
    let reported: f64 = error
        .split("|W|, D and |E| = ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no imbalance in {error}"));
    assert!(
        (reported - stop_value).abs() <= 1e-9 * stop_value.abs(),
        "the imbalance in the message, {reported:e}, is the sample's, {stop_value:e}"
    );
    assert!(error.contains(&format!("(limit {tolerance:e})")), "{error}");
    assert!(!error.contains("particle(s)"), "{error}");
    // Nothing past the last sample that balanced is stored.
    let last: i64 = Connection::open(&db)
        .unwrap()
        .query_row(
            "SELECT COALESCE(MAX(s.step), 0) FROM samples s JOIN campaign_jobs cj ON cj.job_id = s.job_id
             WHERE cj.variant = ?1 AND cj.rate = ?2 AND s.job_id IN (SELECT id FROM jobs WHERE seed = ?3)",
            rusqlite::params![variant, rate, seed],
            |r| r.get(0),
        )
        .unwrap();
    assert!(
        (last as u64) < stop_step,
        "a sample at or past step {stop_step} was stored ({last})"
    );

    readers_say_so(dir.path(), &db, (variant, rate, *seed));
}

/// `status`, `analyze`, `compare` and `report` on the guarded campaign in
/// `db`, whose job `failed` (variant, rate, seed) its guard stopped.
fn readers_say_so(dir: &Path, db: &Path, failed: (&str, &str, i64)) {
    let (variant, rate, seed) = failed;
    let db_arg = db.to_str().unwrap();
    let (status, _) = succeeds(&["status", "--db", db_arg]);
    assert!(status.contains("energy ledger imbalance"), "{status}");

    let (analysis, _) = succeeds(&["analyze", "--db", db_arg, "--bootstrap", "20"]);
    let note = format!(
        "{rate}: 1 job(s) failed (seed(s) {seed}), 1 of them because their energy books did not close"
    );
    assert!(analysis.contains("2/3"), "{analysis}");
    assert!(
        analysis.contains(&note),
        "analyze says so ({note}): {analysis}"
    );
    assert_eq!(
        count(
            db,
            &format!(
                "SELECT COUNT(*) FROM ensemble_densification
                 WHERE variant = '{variant}' AND rate = '{rate}' AND count <> 2"
            )
        ),
        0,
        "the ensemble of {rate} in the guarded variant averages its two finished jobs"
    );

    let (compared, _) = succeeds(&[
        "compare",
        "--db",
        db_arg,
        "--bootstrap",
        "20",
        "--format",
        "json",
        "--out",
        dir.join("figures").to_str().unwrap(),
    ]);
    let report: serde_json::Value = serde_json::from_str(&compared).unwrap();
    let at_rate: Vec<&serde_json::Value> = report["comparisons"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["variant"] == variant && c["rate"] == rate)
        .collect();
    assert!(!at_rate.is_empty(), "{compared}");
    assert!(
        at_rate.iter().all(|c| c["verdict"] != "equivalent")
            && at_rate.iter().any(|c| c["value"]["n"] == 2),
        "a variant with a failed job is never called equivalent, on its two finished seeds: {compared}"
    );
    let notes = report["notes"].to_string();
    assert!(
        notes.contains(&format!(
            "{variant} {rate}: 1 of 3 job(s) failed, 1 because its energy books did not close"
        )),
        "{notes}"
    );
    // At its other rates the variant's jobs are the reference's to the bit.
    // The fits over all rates (rate "all": the rate law, the asymptote)
    // hold the rate with the failed job, so they are never equivalent.
    let others = |pick: &dyn Fn(&serde_json::Value) -> bool| -> Vec<serde_json::Value> {
        report["comparisons"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["variant"] == variant && c["rate"] != rate && pick(c))
            .cloned()
            .collect()
    };
    let per_rate = others(&|c| c["rate"] != "all");
    assert!(!per_rate.is_empty() && per_rate.iter().all(|c| c["difference"] == 0.0));
    let all_rates = others(&|c| c["rate"] == "all");
    assert!(
        !all_rates.is_empty() && all_rates.iter().all(|c| c["verdict"] != "equivalent"),
        "{all_rates:?}"
    );

    let page = dir.join("guarded.html");
    succeeds(&["report", "--db", db_arg, "--out", page.to_str().unwrap()]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("energy ledger imbalance"),
        "the report lists the failed job"
    );
    assert!(
        html.contains("because their energy books did not close"),
        "and the analysis's note"
    );
}

#[test]
fn a_stiff_dashpot_is_refused_before_it_runs_and_a_resolved_one_is_an_ordinary_result() {
    // The scene: 1 Pa s at the default step.
    let scene = [
        "simulate",
        "--set",
        "model.material.shear_viscosity_pa_s=1.0",
        "--rate",
        "v1",
        "--particles",
        "300",
        "--pre-relax-ns",
        "0.5",
        "--post-relax-ns",
        "1",
    ];
    let out = sweep().args(scene).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains(
            "model.material.shear_viscosity_pa_s: must be a viscosity the time step resolves"
        ) && err.contains("the tangential dashpot")
            && err.contains("Take dt ≤"),
        "{err}"
    );
    assert!(!err.contains("energy ledger (zJ)"), "it ran: {err}");
    // At 0.01 T the dashpot is resolved: the job runs and its books close.
    let mut fine = scene.to_vec();
    fine.extend(["--dt-factor", "0.01"]);
    let out = sweep().args(&fine).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &err;
    let ledger = text
        .lines()
        .find(|l| l.starts_with("energy ledger (zJ)"))
        .unwrap_or_else(|| panic!("no ledger line: {text}"));
    let relative: f64 = ledger
        .rsplit('(')
        .next()
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{ledger}"));
    assert!(relative.abs() < 0.01, "{ledger}");
}
