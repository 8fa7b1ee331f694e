//! `sweep verify`: is what the database holds what was computed? SQLite's own
//! checks, every stored state's checksum, every finished job's samples
//! against the hash it recorded, the summaries against their samples, and,
//! with `--replay`, finished jobs run again and compared bit for bit.

use std::collections::HashSet;
use std::path::PathBuf;

use anyhow::bail;
use clap::Args;

use crate::runner::report::human_duration;
use crate::runner::verify::{choose, replay};
use crate::store::verify::Verification;
use crate::store::{Store, Verdict};

#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Check only this campaign's jobs (default: every job of the database).
    #[arg(long)]
    pub campaign: Option<String>,
    /// Run N randomly chosen finished jobs again from scratch and compare
    /// them with what is stored, bit for bit (the choice is seeded by --seed).
    #[arg(long, conflicts_with_all = ["replay_all", "job"], value_parser = super::whole_number)]
    pub replay: Option<usize>,
    /// Run every finished job again (of --campaign, else of the database).
    #[arg(long, conflicts_with = "job")]
    pub replay_all: bool,
    /// Run this finished job again (its id or an unambiguous prefix of it).
    #[arg(long)]
    pub job: Option<String>,
    /// Seed of --replay's choice.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Compare the finished jobs this database shares with OTHER (e.g. a
    /// laptop's against a cluster's) by the hashes of their samples.
    #[arg(long, value_name = "OTHER")]
    pub against: Option<PathBuf>,
    /// Worker threads for the replay (default: available cores).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub jobs: Option<usize>,
}

pub fn run(args: &VerifyArgs) -> anyhow::Result<std::process::ExitCode> {
    let db = super::resolve_db(&args.db)?;
    // Read-only (a running campaign goes on); an older schema is migrated
    // first, and its states, without checksums, are reported unverified.
    let store = Store::open_read_only(&db)?;
    let mut failures: Vec<String> = Vec::new();
    outln!("verify {}", db.display());
    check_sqlite(&store, &mut failures)?;
    check_states(&store, &mut failures)?;
    let campaign_id = match &args.campaign {
        Some(name) => match store.find_campaign(Some(name))? {
            Some((id, _)) => Some(id),
            None => bail!("{}", super::campaign_not_found(&store, Some(name))?),
        },
        None => None,
    };
    let scope: Option<HashSet<String>> = match campaign_id {
        Some(id) => Some(store.jobs(id)?.into_iter().map(|j| j.id).collect()),
        None => None,
    };
    check_jobs(&store, scope.as_ref(), &mut failures)?;
    let to_replay = jobs_to_replay(&store, args, scope.as_ref())?;
    if !to_replay.is_empty() {
        check_replays(&store, &to_replay, args.jobs, &mut failures)?;
    }
    if let Some(other) = &args.against {
        check_against(&store, other, &mut failures)?;
    }
    let verdict = if failures.is_empty() {
        "everything holds".to_string()
    } else {
        format!("FAILED, {} problem(s)", failures.len())
    };
    record(&db, args, campaign_id, &to_replay, &failures, &verdict)?;
    outln!("\nverify: {verdict}");
    if failures.is_empty() {
        Ok(std::process::ExitCode::SUCCESS)
    } else {
        for f in &failures {
            outln!("  {f}");
        }
        Ok(std::process::ExitCode::from(1))
    }
}

/// Store what was checked and found (shown by `sweep report`), unless a
/// running campaign holds the database: then say it was not stored.
fn record(
    db: &std::path::Path,
    args: &VerifyArgs,
    campaign_id: Option<i64>,
    replayed: &[(String, String)],
    failures: &[String],
    verdict: &str,
) -> anyhow::Result<()> {
    let mut checked = vec!["sqlite", "states", "samples", "summaries"]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
    if !replayed.is_empty() {
        checked.push(format!("replay {}", replayed.len()));
    }
    if let Some(other) = &args.against {
        checked.push(format!("against {}", other.display()));
    }
    let inv = crate::provenance::Invocation::current(0);
    let v = Verification {
        at: String::new(),
        campaign_id,
        checked: checked.join(", "),
        problems: failures.len(),
        verdict: verdict.to_string(),
        program_version: inv.program_version,
        build_id: inv.build_id,
        host: inv.host,
    };
    match super::ResultsStore::open(db)? {
        super::ResultsStore::Write(store) => store.record_verification(&v)?,
        super::ResultsStore::ReadOnly(_, pid) => {
            errln!(
                "note: `sweep run` (pid {pid}) holds {}: this verification is not stored",
                db.display()
            )
        }
    }
    Ok(())
}

/// SQLite's integrity_check and foreign_key_check.
fn check_sqlite(store: &Store, failures: &mut Vec<String>) -> anyhow::Result<()> {
    let sqlite = store.sqlite_checks()?;
    outln!(
        "\nSQLite: integrity_check and foreign_key_check: {}",
        if sqlite.is_empty() { "ok" } else { "FAILED" }
    );
    for p in &sqlite {
        outln!("  {p}");
        failures.push(format!("SQLite: {p}"));
    }
    Ok(())
}

/// Every stored state's checksum, a table of them, and each damaged one.
fn check_states(store: &Store, failures: &mut Vec<String>) -> anyhow::Result<()> {
    let states = store.state_checks()?;
    outln!("\nstored states       checked  verified  unverified  damaged");
    for (table, n, ok) in &states.tables {
        let of = |v: Verdict| {
            states
                .findings
                .iter()
                .filter(|f| f.table == *table && f.verdict == v)
                .count()
        };
        outln!(
            "  {table:<17} {n:>7}  {ok:>8}  {:>10}  {:>7}",
            of(Verdict::Unverified),
            of(Verdict::Damaged)
        );
    }
    for f in states
        .findings
        .iter()
        .filter(|f| f.verdict == Verdict::Damaged)
    {
        let what = format!(
            "{} of {} at step {}: does not match its checksum",
            f.table.trim_end_matches('s'),
            f.id,
            f.step
        );
        outln!("  {what}");
        failures.push(what);
    }
    Ok(())
}

/// Every finished job (of `scope`) against its samples hash and summary.
fn check_jobs(
    store: &Store,
    scope: Option<&HashSet<String>>,
    failures: &mut Vec<String>,
) -> anyhow::Result<()> {
    let (checked, findings) = store.job_checks(scope)?;
    outln!("\nfinished jobs: {checked} checked against their samples hash and summary");
    for f in &findings {
        let line = format!("job {}: {}", f.job_id, f.what);
        outln!("  {line}");
        if !f.what.contains("unverified") {
            failures.push(line);
        }
    }
    Ok(())
}

/// The finished jobs (of `scope`) that --job, --replay-all or --replay name.
fn jobs_to_replay(
    store: &Store,
    args: &VerifyArgs,
    scope: Option<&HashSet<String>>,
) -> anyhow::Result<Vec<(String, String)>> {
    let db = store.path();
    let mut finished = store.finished_jobs()?;
    if let Some(ids) = scope {
        finished.retain(|(id, _)| ids.contains(id));
    }
    Ok(if let Some(prefix) = &args.job {
        let found: Vec<_> = finished
            .iter()
            .filter(|(id, _)| id.starts_with(prefix.as_str()))
            .cloned()
            .collect();
        match found.len() {
            1 => found,
            0 => bail!(
                "{}: --job: no finished job whose id starts with {prefix:?}",
                db.display()
            ),
            n => bail!(
                "{}: --job: {prefix:?} names {n} finished jobs: give more of the id",
                db.display()
            ),
        }
    } else if args.replay_all {
        finished
    } else if let Some(n) = args.replay {
        let ids: Vec<String> = finished.iter().map(|(id, _)| id.clone()).collect();
        let chosen: HashSet<String> = choose(&ids, n, args.seed).into_iter().collect();
        finished
            .into_iter()
            .filter(|(id, _)| chosen.contains(id))
            .collect()
    } else {
        Vec::new()
    })
}

/// Run `jobs` again on the pool and compare them with what is stored.
fn check_replays(
    store: &Store,
    jobs: &[(String, String)],
    pool: Option<usize>,
    failures: &mut Vec<String>,
) -> anyhow::Result<()> {
    let workers = super::workers(pool)?;
    outln!(
        "\nreplay: {} finished job(s) from scratch on {workers} worker(s)",
        jobs.len()
    );
    for r in replay(store, jobs, workers)? {
        let verdict = match &r.identical {
            Ok(true) => "identical, bit for bit".to_string(),
            Ok(false) => "DIFFERS from the stored samples".to_string(),
            Err(e) => format!("could not be replayed: {e}"),
        };
        outln!(
            "  job {}: {verdict} ({})",
            r.job_id,
            human_duration(r.seconds)
        );
        if r.identical != Ok(true) {
            failures.push(format!("job {}: replay {verdict}", r.job_id));
        }
    }
    Ok(())
}

/// The jobs both databases finished, compared by their samples' hashes.
fn check_against(
    store: &Store,
    other: &std::path::Path,
    failures: &mut Vec<String>,
) -> anyhow::Result<()> {
    let a = store.against(&Store::open_read_only(other)?)?;
    outln!(
        "\nagainst {}: {} job(s) finished in both: {} agree bit for bit, {} disagree; {} only here, {} only there",
        other.display(),
        a.agree.len() + a.disagree.len(),
        a.agree.len(),
        a.disagree.len(),
        a.only_here.len(),
        a.only_there.len()
    );
    for id in &a.disagree {
        outln!("  job {id}: its samples differ from {}'s", other.display());
        failures.push(format!("job {id}: differs from {}", other.display()));
    }
    for (side, ids) in [("only here", &a.only_here), ("only there", &a.only_there)] {
        for id in ids {
            outln!("  job {id}: {side}");
        }
    }
    Ok(())
}
