//! Criterion benchmarks of the engine: time per step of N = 1000 particles,
//! on every backend of the kernel this CPU runs (`<backend>` is portable,
//! avx2, avx512 or neon), so that the backends are compared in one run.
//!
//! - `step/<backend>/{full,elastic+friction}/{0.5,0.9}`: the two reference
//!   scenes at the initial density and at high density;
//! - `laws/<backend>/…`: the pair kernel alone (one force evaluation, no
//!   motion) on one packing at density 0.9 for elastic alone, elastic plus
//!   each other law in turn, and the full model, so that each law's cost is a
//!   difference;
//! - `off/…`: the kernel with a law switched on with a zero coefficient (it
//!   computes, with no effect) against the same law switched off (compiled
//!   out), on the fastest backend;
//! - `kernel/<backend>`: the full model's kernel;
//! - `v1/<backend>/…`: the v1 job's own state after 20,000 steps of
//!   post-relaxation (density 0.95, where a v1 job spends three quarters of
//!   its steps): a whole step, the kernel, and the kernel without its far
//!   pairs (the difference is what the far pairs' attraction costs);
//! - `cpu/…` (x86-64): what this CPU gives, for a roofline: the clock (a
//!   chain of dependent integer multiplies, 3 cycles each, so that GHz = 3 /
//!   ns) and the throughput of the square root, division and fused
//!   multiply-add the kernel is built of, on the 512-bit registers of the
//!   AVX-512 backend and the 256-bit ones of the AVX2 backend (which needs two
//!   for eight lanes).
//!
//! Throughput is reported in particle-steps: ns per particle-step =
//! 1000 / (Melem/s), or the time per iteration divided by 1000.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sweep::engine::contact::Coefficients;
use sweep::engine::forces::{compute_on, Loads, PairStep};
use sweep::engine::lanes::Backend;
use sweep::engine::neighbor::{FarPairs, PairList};
use sweep::engine::params::{study_rate, Laws};
use sweep::engine::{JobParams, Phase, Simulation, Structure};

const N: usize = 1000;

/// Which laws are on: elastic, viscous, friction, hamaker, bonds.
fn laws(on: [bool; 5]) -> Laws {
    let mut l = Laws::default();
    l.elastic.enabled = on[0];
    l.viscous.enabled = on[1];
    l.friction.enabled = on[2];
    l.hamaker.enabled = on[3];
    l.bonds.enabled = on[4];
    l
}

/// A job of the study advanced to the given density and then held at fixed
/// cell (pre-relaxation at 0.5, post-relaxation after a fast compression).
fn scene(job: &JobParams, density: f64) -> Simulation {
    let mut job = job.clone();
    job.particles = N;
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

/// The state of `base` (positions, velocities, cell) as a fixed-cell scene
/// of `job`'s laws: every law set starts from the same dissipated packing.
fn rescene(base: &Simulation, job: &JobParams) -> Simulation {
    let st = base.state();
    let mut job = job.clone();
    job.particles = N;
    job.protocol.pre_relax_ns = 1e3;
    job.protocol.target_density = 0.95;
    let structure = Structure {
        x: st.x.clone(),
        y: st.y.clone(),
        vx: st.vx.clone(),
        vy: st.vy.clone(),
        omega: st.omega.clone(),
        side: st.side,
    };
    Simulation::with_structure(&job, structure).unwrap()
}

fn with_laws(on: [bool; 5]) -> JobParams {
    let mut job = JobParams::study(1e-4, 1);
    job.model.laws = laws(on);
    job
}

fn bench_scene(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    param: f64,
    mut sim: Simulation,
    backend: Backend,
) {
    sim.set_backend(backend);
    let mut samples = Vec::new();
    group.bench_with_input(BenchmarkId::new(name, param), &param, |b, _| {
        b.iter(|| {
            sim.step(&mut samples).unwrap();
            if samples.len() > 1000 {
                samples.clear();
            }
        })
    });
}

fn configure<'a>(
    c: &'a mut Criterion,
    name: &str,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(N as u64));
    group.sample_size(30);
    group.measurement_time(std::time::Duration::from_secs(3));
    group
}

fn steps(c: &mut Criterion) {
    let mut group = configure(c, "step");
    for (name, on) in [
        ("full", [true; 5]),
        ("elastic+friction", [true, false, true, false, false]),
    ] {
        for density in [0.5, 0.9] {
            let sim = scene(&with_laws(on), density);
            for b in Backend::available() {
                let name = format!("{b}/{name}");
                bench_scene(&mut group, &name, density, sim.clone(), b);
            }
        }
    }
    group.finish();
}

/// Time one evaluation of all pair forces of `sim`'s state (positions and
/// velocities frozen; the history advances as in a step).
fn bench_kernel(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    sim: &Simulation,
    job: &JobParams,
    backend: Backend,
) {
    bench_kernel_on(group, name, sim, sim.state().pairs.clone(), job, backend);
}

/// [`bench_kernel`] on the given pair list over `sim`'s particles.
fn bench_kernel_on(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    sim: &Simulation,
    mut pairs: PairList,
    job: &JobParams,
    backend: Backend,
) {
    let st = sim.state();
    let c = Coefficients::new(&job.model);
    let n = st.x.len();
    let (mut fx, mut fy, mut tq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let kin = st.kinematics();
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut loads = Loads {
                fx: &mut fx,
                fy: &mut fy,
                torque: &mut tq,
                sums: &mut Default::default(),
            };
            let step = PairStep {
                history_dt: 0.04,
                strain_rate: 0.0,
                side: st.side,
                bonds_form: true,
            };
            compute_on(backend, &c, &step, &kin, &mut pairs, &mut loads)
        })
    });
}

fn per_law(c: &mut Criterion) {
    // One packing at density 0.9, compressed with the full model; each law set
    // gets its own pair lists (its own cutoff) over the same positions.
    let base = scene(&with_laws([true; 5]), 0.9);
    let mut group = configure(c, "laws");
    let scenes: [(&str, [bool; 5]); 6] = [
        ("elastic", [true, false, false, false, false]),
        ("elastic+viscous", [true, true, false, false, false]),
        ("elastic+friction", [true, false, true, false, false]),
        ("elastic+hamaker", [true, false, false, true, false]),
        ("elastic+bonds", [true, false, false, false, true]),
        ("full", [true; 5]),
    ];
    for (name, on) in scenes {
        let job = with_laws(on);
        let sim = rescene(&base, &job);
        for b in Backend::available() {
            bench_kernel(&mut group, &format!("{b}/{name}"), &sim, &job, b);
        }
    }
    group.finish();
}

fn off_costs_nothing(c: &mut Criterion) {
    let packing = scene(&with_laws([true; 5]), 0.9);
    let mut group = configure(c, "off");
    // The same elastic+friction kernel; viscous switched off (compiled out)
    // against viscous on with η = 0 (evaluated, adds exactly zero).
    let base = with_laws([true, false, true, false, false]);
    let mut zero_viscous = with_laws([true, true, true, false, false]);
    zero_viscous.model.material.shear_viscosity_pa_s = 0.0;
    for (name, job) in [("viscous-off", &base), ("viscous-on-eta0", &zero_viscous)] {
        let sim = rescene(&packing, job);
        bench_kernel(&mut group, name, &sim, job, Backend::detect());
    }
    group.finish();
}

fn backends(c: &mut Criterion) {
    let job = with_laws([true; 5]);
    let sim = scene(&job, 0.9);
    let mut group = configure(c, "kernel");
    for b in Backend::available() {
        bench_kernel(&mut group, b.name(), &sim, &job, b);
    }
    group.finish();
}

fn v1_job(c: &mut Criterion) {
    let mut job = JobParams::study(study_rate("v1").expect("v1 is a study rate"), 1);
    job.particles = N;
    let mut sim = Simulation::new(&job).unwrap();
    let mut samples = Vec::new();
    while sim.phase() != Phase::PostRelax {
        sim.run(10_000, &mut samples).unwrap();
        samples.clear();
    }
    sim.run(20_000, &mut samples).unwrap();
    let mut group = configure(c, "v1");
    let mut near_only = sim.state().pairs.clone();
    near_only.far = FarPairs::default();
    for b in Backend::available() {
        bench_kernel(&mut group, &format!("{b}/kernel"), &sim, &job, b);
        bench_kernel_on(
            &mut group,
            &format!("{b}/kernel-no-far"),
            &sim,
            near_only.clone(),
            &job,
            b,
        );
        bench_scene(&mut group, &format!("{b}/step"), 0.95, sim.clone(), b);
    }
    group.finish();
}

#[cfg(target_arch = "x86_64")]
fn cpu(c: &mut Criterion) {
    use std::hint::black_box;
    const REPS: u64 = 1 << 16;
    let mut group = c.benchmark_group("cpu");
    group.sample_size(20);
    group.measurement_time(std::time::Duration::from_secs(2));
    // One element is one instruction: ns per instruction = 1000 / (Melem/s).
    group.throughput(Throughput::Elements(REPS));
    group.bench_function("imul-chain", |b| {
        b.iter(|| {
            let mut v = black_box(3u64);
            for _ in 0..REPS / 8 {
                // SAFETY: register arithmetic only.
                unsafe {
                    std::arch::asm!(
                        "imul {v}, {v}", "imul {v}, {v}", "imul {v}, {v}", "imul {v}, {v}",
                        "imul {v}, {v}", "imul {v}, {v}", "imul {v}, {v}", "imul {v}, {v}",
                        v = inout(reg) v,
                        options(pure, nomem, nostack)
                    )
                };
            }
            v
        })
    });
    if Backend::Avx512.supported() {
        for op in ["sqrt-zmm", "div-zmm", "fma-zmm"] {
            group.bench_function(op, |b| {
                // SAFETY: the CPU has AVX-512 (checked above).
                b.iter(|| unsafe { zmm_throughput(op, REPS) })
            });
        }
    }
    if Backend::Avx2.supported() {
        for op in ["sqrt-ymm", "div-ymm", "fma-ymm"] {
            group.bench_function(op, |b| {
                // SAFETY: the CPU has AVX2 and FMA (checked above).
                b.iter(|| unsafe { ymm_throughput(op, REPS) })
            });
        }
    }
    group.finish();
}

/// `unsafe fn $name(op, reps)`: `reps` square roots, divisions or fused
/// multiply-adds of one vector register (`op` names them, with the suffix
/// `$suffix`), in sixteen independent chains (enough to cover their latency),
/// so that the time is the instruction's throughput. The operands stay away
/// from 1 and other values a divider might short-cut: √v · 1.3 tends to
/// 1.69, 1.7/v alternates between v and 1.7/v.
macro_rules! throughput {
    ($name:ident, $features:literal, $set1:ident, $zero:ident, $sqrt:ident, $mul:ident,
     $div:ident, $fmadd:ident, $store:ident, $lanes:literal, $suffix:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        unsafe fn $name(op: &str, reps: u64) -> f64 {
            use std::arch::x86_64::*;
            use std::hint::black_box;
            let mut a = [$zero(); 16];
            for (k, v) in a.iter_mut().enumerate() {
                *v = $set1(black_box(1.1 + 0.05 * k as f64));
            }
            let (scale, over) = ($set1(1.3), $set1(1.7));
            let (one, eps) = ($set1(1.0000001), $set1(black_box(1e-9)));
            macro_rules! chains {
                ($x:ident => $e:expr) => {
                    for _ in 0..reps / 128 {
                        for _ in 0..8 {
                            for $x in &mut a {
                                *$x = $e;
                            }
                        }
                        a = black_box(a);
                    }
                };
            }
            match op.strip_suffix($suffix) {
                Some("sqrt") => chains!(v => $mul($sqrt(*v), scale)),
                Some("div") => chains!(v => $div(over, *v)),
                _ => chains!(v => $fmadd(*v, one, eps)),
            }
            let mut out = [0.0; $lanes];
            let mut total = 0.0;
            for v in a {
                unsafe { $store(out.as_mut_ptr(), v) };
                total += out.iter().sum::<f64>();
            }
            total
        }
    };
}

throughput!(
    zmm_throughput,
    "avx512f",
    _mm512_set1_pd,
    _mm512_setzero_pd,
    _mm512_sqrt_pd,
    _mm512_mul_pd,
    _mm512_div_pd,
    _mm512_fmadd_pd,
    _mm512_storeu_pd,
    8,
    "-zmm"
);
throughput!(
    ymm_throughput,
    "avx2,fma",
    _mm256_set1_pd,
    _mm256_setzero_pd,
    _mm256_sqrt_pd,
    _mm256_mul_pd,
    _mm256_div_pd,
    _mm256_fmadd_pd,
    _mm256_storeu_pd,
    4,
    "-ymm"
);

#[cfg(not(target_arch = "x86_64"))]
fn cpu(_: &mut Criterion) {}

criterion_group!(
    benches,
    steps,
    per_law,
    off_costs_nothing,
    backends,
    v1_job,
    cpu
);
criterion_main!(benches);
