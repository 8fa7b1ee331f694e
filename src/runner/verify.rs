//! `sweep verify --replay`: finished jobs run again from scratch on a pool
//! and compared, bit for bit, with what the database holds.

use crate::engine::{JobParams, Sample, Simulation, ValidParams};
use crate::store::verify::hash_of_samples;
use crate::store::{Store, StoreError};

/// `n` of `ids` chosen at random with `seed` (the same choice for the same
/// ids and seed), in the order of `ids`; all of them when `n` ≥ their count.
pub fn choose(ids: &[String], n: usize, seed: u64) -> Vec<String> {
    if n >= ids.len() {
        return ids.to_vec();
    }
    // A seeded Fisher–Yates over the indices (SplitMix64).
    let mut state = seed ^ 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let mut order: Vec<usize> = (0..ids.len()).collect();
    for k in (1..order.len()).rev() {
        let j = (next() % (k as u64 + 1)) as usize;
        order.swap(k, j);
    }
    let mut picked: Vec<usize> = order[..n].to_vec();
    picked.sort_unstable();
    picked.into_iter().map(|k| ids[k].clone()).collect()
}

/// What replaying one job found.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    pub job_id: String,
    /// Whether the replayed samples are the stored ones, bit for bit (Err:
    /// why the job could not be replayed).
    pub identical: Result<bool, String>,
    pub seconds: f64,
}

/// Run each job of `jobs` (id, stored parameters as JSON) from scratch on a
/// pool of `workers` threads and compare its samples with those stored in
/// `store`.
pub fn replay(
    store: &Store,
    jobs: &[(String, String)],
    workers: usize,
) -> Result<Vec<Replay>, StoreError> {
    let stored: Vec<String> = jobs
        .iter()
        .map(|(id, _)| store.stored_samples_hash(id))
        .collect::<Result<_, _>>()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers.max(1))
        .thread_name(|k| format!("sweep-verify-{k}"))
        .build()
        .expect("verify pool");
    let runs: Vec<(Result<Vec<Sample>, String>, f64)> = pool.install(|| {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|(_, json)| {
                let t = std::time::Instant::now();
                let samples = run_whole(json);
                (samples, t.elapsed().as_secs_f64())
            })
            .collect()
    });
    jobs.iter()
        .zip(stored)
        .zip(runs)
        .map(|(((id, _), stored), (samples, seconds))| {
            let identical = match samples {
                Ok(s) => Ok(hash_of_samples(id, &s)? == stored),
                Err(e) => Err(e),
            };
            Ok(Replay {
                job_id: id.clone(),
                identical,
                seconds,
            })
        })
        .collect()
}

/// A job of stored parameters run from its start to its end: its samples.
fn run_whole(params_json: &str) -> Result<Vec<Sample>, String> {
    let params: JobParams =
        serde_json::from_str(params_json).map_err(|e| format!("its parameters: {e}"))?;
    let params = ValidParams::new(params).map_err(|e| e.to_string())?;
    let mut sim = Simulation::new(&params).map_err(|e| e.to_string())?;
    let mut samples = Vec::new();
    sim.run_to_end(&mut samples).map_err(|e| e.to_string())?;
    Ok(samples)
}
