//! Seeding a submission's shards: each array task's database, made by
//! `sweep submit` before anything runs (from then on the task is its only
//! writer), holds the campaign with the task's jobs, the checkpoints they
//! resume from, and the shared prefixes the others can start from.

use std::collections::HashMap;

use super::Manifest;
use crate::store::prefixes::StoredPrefix;
use crate::store::{Store, StoreError, Verdict};
use crate::sweep::{Campaign, Job};

/// Make every task's shard of `manifest`: its share of `jobs` registered
/// under `campaign`, each with its checkpoint in `store` if it has one, else
/// its seed's shared prefix if `store` holds one that verifies (a checkpoint
/// older than checksums goes over unverified, as it is). A checkpoint
/// that does not verify is never seeded: the job's progress in `store` is
/// discarded (its row says why) and the job starts again in its task.
pub fn seed_shards(
    store: &mut Store,
    campaign: &Campaign,
    jobs: &[Job],
    manifest: &Manifest,
) -> Result<(), StoreError> {
    let by_id: HashMap<&str, &Job> = jobs.iter().map(|j| (j.id.as_str(), j)).collect();
    for t in &manifest.tasks {
        let mut shard = Store::open(&t.shard)?;
        let mut part = campaign.clone();
        part.jobs = t
            .jobs
            .iter()
            .map(|j| by_id[j.id.as_str()].clone())
            .collect();
        shard.register(&part)?;
        for j in &t.jobs {
            let checkpoint = match store.checkpoint_with_phase(&j.id)? {
                Some((_, c)) if c.verdict == Verdict::Damaged => {
                    store.discard_progress(
                        &j.id,
                        &format!("its checkpoint at step {} did not match its checksum when sweep submit read it: its stored samples were discarded and it starts again", c.step),
                    )?;
                    None
                }
                c => c,
            };
            if let Some((phase, c)) = checkpoint {
                shard.seed_checkpoint(&j.id, &phase, &c)?;
            } else if let Some(p) = by_id[j.id.as_str()].params.prefix() {
                // insert_prefix keeps one copy of a prefix that several of
                // the task's jobs share.
                if let StoredPrefix::Verified(record) = store.prefix(&p.id)? {
                    shard.insert_prefix(&record)?;
                }
            }
        }
    }
    Ok(())
}
