//! Golden results: the samples and final state of one small job per law set,
//! pinned by hash. A change that alters results fails here until
//! `MODEL_VERSION` is bumped and the new hashes are written in the same
//! commit (ARCHITECTURE.md, "Determinism").

mod common;

use common::short_job;
use sweep::engine::lanes::Backend;
use sweep::engine::{JobParams, Simulation, MODEL_VERSION};

/// The model version these hashes belong to.
const GOLDEN_VERSION: u32 = 3;

/// (law set, BLAKE3 of the samples' CSV rows and the final state hash).
const GOLDEN: [(&str, &str); 7] = [
    (
        "all laws",
        "3727e04e71423edb7c2f1a24e82b519c97894ecad701996cf15f419db2320578",
    ),
    (
        "no elastic",
        "20e924d74ea7cd6b9e3fed90258cf1c2fcdb061b0cf562e42f00f00b38e4a495",
    ),
    (
        "no viscous",
        "3b6458ddad57606978ceaa66e07f2cab94d039aa7218ac1c3b815f6eada35ae7",
    ),
    (
        "no friction",
        "aa769cfeaeb4b1c87075e26be3b7113a99f72c2e2f25f07cbebb6f36ffcbcf18",
    ),
    (
        "no hamaker",
        "a6935c4fa5496d05eb346825c7eb4c354cdff8eced3cb41a0f12469f858cf822",
    ),
    (
        "no bonds",
        "41d6b4ef1c90454bf0687cc315145713bd007f4b13c22d247a8f1435d2a03d17",
    ),
    (
        "plain Hertz",
        "d1857b9ab51806828d21ecd5c0ff84506cc88364404bd98f86090f952606977a",
    ),
];

fn job(set: &str) -> JobParams {
    let mut job = short_job(100, 1);
    let laws = &mut job.model.laws;
    match set {
        "all laws" => {}
        "no elastic" => laws.elastic.enabled = false,
        "no viscous" => laws.viscous.enabled = false,
        "no friction" => laws.friction.enabled = false,
        "no hamaker" => laws.hamaker.enabled = false,
        "no bonds" => laws.bonds.enabled = false,
        "plain Hertz" => laws.elastic.c_h = 0.0,
        other => panic!("unknown law set {other}"),
    }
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
        h.update(s.csv_row().as_bytes());
        h.update(b"\n");
    }
    h.update(end.as_bytes());
    h.finalize().to_hex().to_string()
}

#[test]
fn each_law_set_gives_its_pinned_results_on_every_backend() {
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
