//! How jobs fail (issue 15): each kind of instability the stability map
//! finds ends, through the real `sweep run` on a real database, as a failed
//! job whose message names the step, the particles and the quantity; the
//! other jobs go on, and nothing non-finite or absurd is stored, for any job.

use crate::common::cli::{count, sweep};
use rusqlite::Connection;

#[test]
fn every_failure_kind_is_a_failed_job_with_its_reason_and_clean_rows() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("edges.json");
    // The reference runs; dt = 4 T blows up (past the bonded tangential
    // spring's 2.5 T); a kinetic-energy limit below the agitation of the
    // compression trips; an overlap limit below its overlaps trips; dt =
    // 10 T with both limits as wide as validation lets them be is still
    // stopped by one of the checks (without the bound on the kinetic-energy
    // limit it stored a contact stress of 1e12 MPa before it went
    // non-finite: the checks of non-finite values and of a contact stress
    // above 100 E are the last line behind them).
    std::fs::write(
        &spec,
        r#"{"name": "edges", "particles": 100,
            "protocol": {"pre_relax_ns": 0.05, "post_relax_ns": 0.05, "target_density": 0.85},
            "axes": [
              {},
              {"protocol.dt_factor": [4.0]},
              {"protocol.limits.max_kinetic_energy": [1e-9]},
              {"protocol.limits.max_overlap_d": [0.002]},
              {"zip": {"protocol.dt_factor": [10.0],
                       "protocol.limits.max_overlap_d": [0.999],
                       "protocol.limits.max_kinetic_energy": [1.0]}}
            ],
            "rates": [{"name": "fast", "strain_per_step": 1e-4, "seeds": [3]}]}"#,
    )
    .unwrap();
    let db = dir.path().join("edges.sqlite");
    let out = sweep()
        .args(["run", spec.to_str().unwrap(), "--db", db.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(3), "some jobs failed: {err}");
    assert_eq!(
        count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        1
    );
    let conn = Connection::open(&db).unwrap();
    let mut st = conn
        .prepare(
            "SELECT cj.variant, j.error FROM jobs j JOIN campaign_jobs cj ON cj.job_id = j.id
             WHERE j.status = 'failed' ORDER BY cj.variant",
        )
        .unwrap();
    let failed: Vec<(String, String)> = st
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(failed.len(), 4, "{failed:?}");
    for (variant, error) in &failed {
        assert!(
            error.contains("instability at step") && error.contains("particle(s) ["),
            "{variant}: {error}"
        );
        let quantity = if variant.contains("dt_factor=10") {
            ""
        } else if variant.contains("max_kinetic_energy") {
            "kinetic energy per particle"
        } else if variant.contains("max_overlap_d") {
            "overlap h/d"
        } else {
            // dt = 4 T: whichever check the blow-up reaches first.
            ""
        };
        assert!(error.contains(quantity), "{variant}: {error}");
        assert!(
            err.contains(error.as_str()) || err.contains("instability"),
            "{err}"
        );
    }
    // Nothing absurd stored, for any job: every value of every sample is
    // finite (SQLite stores NaN as NULL) and below 1e12 in magnitude.
    let columns = [
        "pressure_mpa",
        "stress_xx_mpa",
        "stress_yy_mpa",
        "kinetic_energy_zj",
        "rotational_energy_zj",
        "max_overlap",
        "coordination",
        "work_zj",
        "viscous_zj",
        "slip_zj",
        "imbalance_zj",
    ];
    for c in columns {
        let bad = count(
            &db,
            &format!("SELECT COUNT(*) FROM samples WHERE {c} IS NULL OR ABS({c}) > 1e12"),
        );
        assert_eq!(bad, 0, "{c}: {bad} absurd values");
    }
    let kinds = ["kinetic energy per particle", "overlap h/d"];
    for kind in kinds {
        assert!(
            failed.iter().any(|(_, e)| e.contains(kind)),
            "no failure of kind {kind}: {failed:?}"
        );
    }
    // The job that ran has its ledger, and it closes.
    let relative: f64 = conn
        .query_row(
            "SELECT relative_imbalance FROM energy_ledger WHERE status = 'done'",
            [],
            |r| r.get(0),
        )
        .unwrap();
    assert!(relative.abs() < 0.05, "relative imbalance {relative}");
}
