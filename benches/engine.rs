//! Criterion benchmarks of the engine: time per step of N = 1000 particles at
//! densities 0.5 and 0.9, for the full model and for the elastic + friction
//! scene. Throughput is reported in particle-steps: ns per particle-step =
//! 1000 / (Melem/s).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sweep::engine::{JobParams, Phase, Simulation};

const N: usize = 1000;

/// A job of the study, advanced to a state at the given density and then held
/// at fixed cell (pre-relaxation at 0.5, post-relaxation at 0.9).
fn scene(full: bool, density: f64) -> Simulation {
    let mut job = JobParams::study(1e-4, 1);
    job.particles = N;
    if !full {
        let laws = &mut job.model.laws;
        laws.viscous.enabled = false;
        laws.hamaker.enabled = false;
        laws.bonds.enabled = false;
    }
    let mut samples = Vec::new();
    if density <= 0.5 {
        job.protocol.pre_relax_ns = 1e3;
        let mut sim = Simulation::new(&job).unwrap();
        sim.run(5_000, &mut samples).unwrap();
        sim
    } else {
        job.protocol.pre_relax_ns = 0.0;
        job.protocol.target_density = density;
        job.protocol.post_relax_ns = 1e3;
        let mut sim = Simulation::new(&job).unwrap();
        while sim.phase() == Phase::Compression {
            sim.run(u64::MAX, &mut samples).unwrap();
        }
        sim.run(2_000, &mut samples).unwrap();
        sim
    }
}

fn steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.throughput(Throughput::Elements(N as u64));
    group.sample_size(30);
    group.measurement_time(std::time::Duration::from_secs(4));
    for (name, full) in [("full", true), ("elastic+friction", false)] {
        for density in [0.5, 0.9] {
            let mut sim = scene(full, density);
            let mut samples = Vec::new();
            group.bench_with_input(BenchmarkId::new(name, density), &density, |b, _| {
                b.iter(|| {
                    sim.step(&mut samples).unwrap();
                    if samples.len() > 1000 {
                        samples.clear();
                    }
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
