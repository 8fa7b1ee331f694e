//! Campaigns end to end, through the real `sweep` binary on real specs and
//! SQLite databases: their life (plan, run, interruptions, resume, queries),
//! failed jobs, a full disk, shared prefixes, variants and adaptive ensembles, the trail a user reads, and
//! scale-out on a real Slurm cluster.

mod disk;
mod failures;
mod ledger_guard;
mod lifecycle;
mod prefix;
mod slurm;
mod trail;
mod variants;
mod verify;
