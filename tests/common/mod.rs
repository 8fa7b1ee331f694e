//! Shared helpers of the integration tests: short protocols that still run every phase.

pub mod cli;
pub mod lattice;

use sweep::engine::{JobParams, ModelParams, Sample, Simulation};

/// A short job of `particles` particles: 0.2 ns of pre-relaxation, compression
/// 0.5 → 0.8 at ε = 1e−4 per step (≈ 2,300 steps), 0.2 ns of post-relaxation.
pub fn short_job(particles: usize, seed: u64) -> JobParams {
    let mut job = JobParams::study(1e-4, seed);
    job.particles = particles;
    job.protocol.pre_relax_ns = 0.2;
    job.protocol.post_relax_ns = 0.2;
    job.protocol.target_density = 0.8;
    job.protocol.sampling.pre_relax_interval_ns = 0.02;
    job.protocol.sampling.density_step = 0.01;
    job.protocol.sampling.post_relax_first_ns = 0.005;
    job.protocol.sampling.post_relax_per_decade = 10;
    job
}

/// Run a job to the end; samples and the final state hash.
pub fn run_to_end(job: &JobParams) -> (Vec<Sample>, String) {
    let mut sim = Simulation::new(job).expect("job starts");
    let mut samples = Vec::new();
    sim.run_to_end(&mut samples).expect("job runs");
    (samples, sim.state_hash())
}

/// Bitwise equality of two sample lists (f64 compared by bits).
pub fn same_samples(a: &[Sample], b: &[Sample]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.csv_row() == y.csv_row())
}

/// The law sets the golden test pins and the reference test compares: every
/// law, each law off, and plain Hertz (c_H = 0).
pub const LAW_SETS: [&str; 7] = [
    "all laws",
    "no elastic",
    "no viscous",
    "no friction",
    "no hamaker",
    "no bonds",
    "plain Hertz",
];

/// Switch `model`'s laws to the named set of [`LAW_SETS`].
pub fn apply_law_set(model: &mut ModelParams, set: &str) {
    let laws = &mut model.laws;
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
}

/// Every backend of the pair kernel this CPU runs, named in the test's output
/// (`--nocapture` shows it), after checking against the CPU's own feature
/// flags that none which it could run is missing: a backend that detection
/// dropped would otherwise go untested without a word.
pub fn every_backend_of_this_cpu(test: &str) -> Vec<sweep::engine::lanes::Backend> {
    use sweep::engine::lanes::Backend;
    let backends = Backend::available();
    let names: Vec<&str> = backends.iter().map(|b| b.name()).collect();
    eprintln!("{test}: backends {}", names.join(", "));
    let mut expected = vec![Backend::Portable];
    #[cfg(target_arch = "x86_64")]
    {
        let has = |f: &str| match f {
            "avx2" => std::is_x86_feature_detected!("avx2"),
            "fma" => std::is_x86_feature_detected!("fma"),
            "popcnt" => std::is_x86_feature_detected!("popcnt"),
            "avx512f" => std::is_x86_feature_detected!("avx512f"),
            "avx512vl" => std::is_x86_feature_detected!("avx512vl"),
            "avx512bw" => std::is_x86_feature_detected!("avx512bw"),
            "avx512dq" => std::is_x86_feature_detected!("avx512dq"),
            _ => unreachable!(),
        };
        if ["avx2", "fma", "popcnt"].iter().all(|f| has(f)) {
            expected.push(Backend::Avx2);
        }
        if ["avx512f", "avx512vl", "avx512bw", "avx512dq", "popcnt"]
            .iter()
            .all(|f| has(f))
        {
            expected.push(Backend::Avx512);
        }
    }
    #[cfg(target_arch = "aarch64")]
    expected.push(Backend::Neon);
    expected.sort();
    let mut found = backends.clone();
    found.sort();
    assert_eq!(
        found, expected,
        "{test}: the CPU's features call for these backends"
    );
    backends
}
