//! Shared prefixes (issue 30, item 5): every rate of a seed and scene starts
//! from the same structure and preliminary relaxation, computed once and
//! stored; a job started from it gives the samples of the job computed whole,
//! bit for bit, and a stored prefix that does not verify is never used.

use std::path::Path;

use crate::common::cli::{count, samples_hash};
use crate::common::{run_to_end, same_samples, short_job};
use rusqlite::Connection;
use sweep::engine::{Sample, Simulation};

/// Run `sim` until it stands at the end of its prefix; the samples so far.
fn run_prefix(sim: &mut Simulation) -> Vec<Sample> {
    let mut samples = Vec::new();
    while !sim.at_prefix_end() {
        sim.run(u64::MAX, &mut samples).unwrap();
    }
    samples
}

#[test]
fn a_rate_started_from_another_rates_prefix_gives_the_whole_jobs_samples() {
    let (slow, fast) = {
        let mut slow = short_job(60, 3);
        slow.strain_per_step = 5e-5;
        let mut fast = slow.clone();
        fast.strain_per_step = 2e-4;
        // A compression-only knob differs too: the prefix is still shared.
        fast.protocol.post_relax_ns = 0.1;
        (slow, fast)
    };
    let mut source = Simulation::new(&slow).unwrap();
    let prefix_samples = run_prefix(&mut source);
    assert!(!prefix_samples.is_empty());
    let state = source
        .prefix_checkpoint()
        .expect("at the end of the prefix");
    // The prefix's ids agree; the jobs' do not.
    let (ps, pf) = (source.params().prefix().unwrap(), {
        let f = sweep::engine::ValidParams::new(fast.clone()).unwrap();
        f.prefix().unwrap().clone()
    });
    assert_eq!(ps, &pf);

    let mut sim = Simulation::restore_prefix(&fast, &state).unwrap();
    let mut samples = prefix_samples;
    sim.run_to_end(&mut samples).unwrap();
    let (whole, hash) = run_to_end(&fast);
    assert!(
        same_samples(&samples, &whole),
        "{} samples from the prefix, {} whole",
        samples.len(),
        whole.len()
    );
    assert_eq!(sim.state_hash(), hash);

    // Only there: before its end, or as another scene's, it is refused.
    let mut other = slow.clone();
    other.seed = 4;
    let err = Simulation::restore_prefix(&other, &state).err().unwrap();
    assert!(
        err.to_string().contains("belongs to other parameters"),
        "{err}"
    );
    let mut other = slow.clone();
    other.protocol.dt_factor = 0.03;
    assert!(Simulation::restore_prefix(&other, &state).is_err());
    assert!(Simulation::new(&slow)
        .unwrap()
        .prefix_checkpoint()
        .is_none());
    // Nor is a prefix a checkpoint, or a checkpoint a prefix.
    assert!(Simulation::restore(&slow, &state).is_err());
    assert!(Simulation::restore_prefix(&slow, &source.checkpoint()).is_err());
    let mut later = Simulation::new(&slow).unwrap();
    run_prefix(&mut later);
    later.run(10, &mut Vec::new()).unwrap();
    assert!(later.prefix_checkpoint().is_none());
    let err = Simulation::restore_prefix(&slow, &later.checkpoint())
        .err()
        .unwrap();
    assert!(
        err.to_string().contains("belongs to other parameters"),
        "{err}"
    );
}

fn spec(dir: &Path, name: &str, rates: &str) -> String {
    let path = dir.join(format!("{name}.json"));
    std::fs::write(
        &path,
        format!(
            r#"{{"name": "{name}", "particles": 60,
                "protocol": {{"pre_relax_ns": 0.2, "post_relax_ns": 0.1, "target_density": 0.8,
                              "sampling": {{"pre_relax_interval_ns": 0.02, "density_step": 0.01}}}},
                "rates": [{rates}]}}"#
        ),
    )
    .unwrap();
    path.to_str().unwrap().to_string()
}

/// `sweep run SPEC --db DB EXTRA…`, which must succeed; its stderr.
fn run(spec: &str, db: &Path, extra: &[&str]) -> String {
    let mut args = vec!["run", spec, "--db", db.to_str().unwrap()];
    args.extend_from_slice(extra);
    crate::common::cli::succeeds(&args).1
}

#[test]
fn a_campaign_pays_for_a_prefix_once_per_seed_with_the_same_samples() {
    let dir = tempfile::tempdir().unwrap();
    let two = r#"{"name": "slow", "strain_per_step": 5e-5, "seeds": 2},
                 {"name": "fast", "strain_per_step": 2e-4, "seeds": 2}"#;
    let spec2 = spec(dir.path(), "two", two);
    let shared = dir.path().join("shared.sqlite");
    let whole = dir.path().join("whole.sqlite");
    // One worker: the slow jobs (longest first) compute the prefixes, the
    // fast ones start from them.
    let err = run(&spec2, &shared, &["--jobs", "1"]);
    run(&spec2, &whole, &["--jobs", "2", "--no-shared-prefixes"]);
    assert_eq!(samples_hash(&shared), samples_hash(&whole));
    assert_eq!(count(&shared, "SELECT COUNT(*) FROM prefixes"), 2);
    assert_eq!(
        count(
            &shared,
            "SELECT COUNT(*) FROM jobs j JOIN prefixes p ON p.id = j.prefix_id
             WHERE j.strain_per_step = 2e-4 AND p.source_job IN (SELECT id FROM jobs WHERE strain_per_step = 5e-5)"
        ),
        2,
        "{err}"
    );
    assert_eq!(
        count(
            &shared,
            "SELECT COUNT(*) FROM jobs WHERE prefix_id IS NOT NULL"
        ),
        2
    );
    assert_eq!(count(&whole, "SELECT COUNT(*) FROM prefixes"), 0);
    assert_eq!(
        count(
            &whole,
            "SELECT COUNT(*) FROM jobs WHERE prefix_id IS NOT NULL"
        ),
        0
    );
    let log = std::fs::read_to_string(dir.path().join("shared.log")).unwrap();
    assert_eq!(
        log.matches("from its seed's shared prefix").count(),
        2,
        "{log}"
    );

    // A flipped byte in seed 1's stored prefix: the next job of that seed
    // (a new rate) says so, computes its own prefix and stores it in place,
    // and its samples are still those of the job computed whole; seed 2's
    // new job starts from its intact prefix.
    let conn = Connection::open(&shared).unwrap();
    let (id, mut state): (String, Vec<u8>) = conn
        .query_row(
            "SELECT p.id, p.state FROM prefixes p JOIN jobs j ON j.id = p.source_job WHERE j.seed = 1",
            [],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    let k = state.len() / 2;
    state[k] ^= 0x10;
    conn.execute(
        "UPDATE prefixes SET state = ?2 WHERE id = ?1",
        rusqlite::params![id, state],
    )
    .unwrap();
    drop(conn);
    let three = format!(r#"{two}, {{"name": "faster", "strain_per_step": 4e-4, "seeds": 2}}"#);
    let spec3 = spec(dir.path(), "three", &three);
    let err = run(&spec3, &shared, &["--jobs", "1"]);
    assert!(
        err.contains("faster seed 1: prefix") && err.contains("checksum does not match"),
        "{err}"
    );
    run(&spec3, &whole, &["--jobs", "2", "--no-shared-prefixes"]);
    assert_eq!(samples_hash(&shared), samples_hash(&whole));
    assert_eq!(
        count(
            &shared,
            "SELECT COUNT(*) FROM jobs WHERE strain_per_step = 4e-4 AND seed = 1 AND prefix_id IS NULL"
        ),
        1
    );
    assert_eq!(
        count(
            &shared,
            "SELECT COUNT(*) FROM jobs WHERE strain_per_step = 4e-4 AND seed = 2 AND prefix_id IS NOT NULL"
        ),
        1
    );
    // The damaged prefix was replaced by the one the job computed.
    assert_eq!(
        count(
            &shared,
            &format!("SELECT COUNT(*) FROM prefixes p JOIN jobs j ON j.id = p.source_job WHERE p.id = '{id}' AND j.strain_per_step = 4e-4")
        ),
        1
    );
}
