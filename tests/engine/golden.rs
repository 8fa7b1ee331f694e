//! Golden results: the samples and final state of one small job per law set,
//! pinned by hash. A change that alters results fails here until
//! `MODEL_VERSION` is bumped and the new hashes are written in the same
//! commit (ARCHITECTURE.md, "Determinism").

use crate::common;
use crate::common::short_job;
use sweep::engine::lanes::Backend;
use sweep::engine::{JobParams, Simulation, MODEL_VERSION};

/// The model version these hashes belong to.
const GOLDEN_VERSION: u32 = 4;

/// (law set, BLAKE3 of the samples' CSV rows and the final state hash).
const GOLDEN: [(&str, &str); 7] = [
    (
        "all laws",
        "566706be7b39b917f688dd18ff0ecf938d4b1e02256eaed3607eeee2c5e3687c",
    ),
    (
        "no elastic",
        "60dad8a62954df6e4f96f46f20cbc45c0bcebc49942f07c56cbc449d1d6f480f",
    ),
    (
        "no viscous",
        "0e2af73610b664751157ffb274cfa3d30f5c955b00108c63ed6c26e55e4abe67",
    ),
    (
        "no friction",
        "ea11296d68086ef1d16ec01ae8c8f2b2a59811f1395133c11df4976ed524edbe",
    ),
    (
        "no hamaker",
        "13532bdcf8f8fbc03cc9d9b3eb1bdd25aaa4218ee29a5fd7b44b069056aa0f32",
    ),
    (
        "no bonds",
        "ad7d3c9e6228f77198613ad9669e059e2507cadff3bf8ec05f7b77b605953a67",
    ),
    (
        "plain Hertz",
        "3f387cf42ca05e73636b8f9bc5c178d21513c6a355c9a319ae0a0409b83ea281",
    ),
];

fn job(set: &str) -> JobParams {
    let mut job = short_job(100, 1);
    common::apply_law_set(&mut job.model, set);
    job
}

/// The hash of a whole job on one backend of the pair kernel: every sample row, then the final state; a job
/// that stops with an error hashes the rows so far and the message.
fn hash(job: &JobParams, backend: Backend) -> String {
    let mut sim = Simulation::new(job).expect("job starts");
    sim.set_backend(backend);
    let mut samples = Vec::new();
    let end = match sim.run_to_end(&mut samples) {
        Ok(()) => sim.state_hash(),
        Err(e) => format!("error: {e}"),
    };
    let mut h = blake3::Hasher::new();
    for s in &samples {
        h.update(s.trajectory_row().as_bytes());
        h.update(b"\n");
    }
    h.update(end.as_bytes());
    h.finalize().to_hex().to_string()
}

#[test]
fn each_law_set_gives_its_pinned_results_on_every_backend() {
    common::every_backend_of_this_cpu("golden");
    for backend in Backend::available() {
        let found: Vec<(&str, String)> = GOLDEN
            .iter()
            .map(|&(set, _)| (set, hash(&job(set), backend)))
            .collect();
        let changed: Vec<String> = GOLDEN
            .iter()
            .zip(&found)
            .filter(|((_, want), (_, got))| want != got)
            .map(|((set, want), (_, got))| format!("{set}: pinned {want:?}, now {got:?}"))
            .collect();
        assert!(
            changed.is_empty() && MODEL_VERSION == GOLDEN_VERSION,
            "results changed on {backend:?} (MODEL_VERSION {MODEL_VERSION}, hashes of version {GOLDEN_VERSION}):\n{}\n\
             If the change is meant, bump MODEL_VERSION and write these hashes and GOLDEN_VERSION in the same commit:\n{}",
            changed.join("\n"),
            found
                .iter()
                .map(|(set, h)| format!("    ({set:?}, {h:?}),"))
                .collect::<Vec<_>>()
                .join("\n")
        );
    }
}
