//! Golden results: the samples and final state of one small job per law set,
//! pinned by hash. A change that alters results fails here until
//! `MODEL_VERSION` is bumped and the new hashes are written in the same
//! commit (ARCHITECTURE.md, "Determinism").

use crate::common;
use crate::common::short_job;
use sweep::engine::lanes::Backend;
use sweep::engine::{JobParams, Simulation, MODEL_VERSION};

/// The model version these hashes belong to.
const GOLDEN_VERSION: u32 = 5;

/// (law set, BLAKE3 of the samples' CSV rows and the final state hash).
const GOLDEN: [(&str, &str); 7] = [
    (
        "all laws",
        "8cea0f05099ca6c02f65b888b0d7fabb30bcb76dce4a0f2c82799005004ff949",
    ),
    (
        "no elastic",
        "60dad8a62954df6e4f96f46f20cbc45c0bcebc49942f07c56cbc449d1d6f480f",
    ),
    (
        "no viscous",
        "f92fb4ca619b8d3c5f70995c9b56929185593d7601fc619ad715d59d2154fdfa",
    ),
    (
        "no friction",
        "acedd336601fbd5216efcdd7cf84b6929fdc259a45eb8c52fad8cc029b22f31f",
    ),
    (
        "no hamaker",
        "94c42f49769309c540573a2ac8f1856503b03a31367f94a0858d50351863f363",
    ),
    (
        "no bonds",
        "bd956c03e8cbda9b64dcf7f9598b9a249bde136743082d283df423deb107d003",
    ),
    (
        "plain Hertz",
        "47b06d73b078e23b35bef27e1d007f8a0d165ef349c59ca95866b513911824f2",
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
