//! Virial stress (MODEL.md §4) against hand computations: two overlapping
//! particles, a square lattice under compression, and the isotropy of the
//! stress of isotropic packings.

use crate::common;
use sweep::engine::{JobParams, Simulation, Structure};

/// Elastic-only scene parameters for hand-made structures (no attraction,
/// no friction, no viscosity, no bonds), held at fixed cell.
fn elastic_only(particles: usize) -> JobParams {
    let mut job = JobParams::study(1e-5, 1);
    job.particles = particles;
    let laws = &mut job.model.laws;
    laws.viscous.enabled = false;
    laws.friction.enabled = false;
    laws.hamaker.enabled = false;
    laws.bonds.enabled = false;
    job.protocol.pre_relax_ns = 1e3;
    job
}

#[test]
fn two_overlapping_particles() {
    let mut job = elastic_only(2);
    job.protocol.target_density = 0.02;
    let side = 10.0;
    // Centres 0.97 d apart along (3, 4)/5: overlap h = 0.03.
    let r = 0.97;
    let (nx, ny) = (0.6, 0.8);
    let x = vec![4.0, 4.0 + r * nx];
    let y = vec![4.0, 4.0 + r * ny];
    let sim = Simulation::with_structure(&job, Structure::at_rest(x, y, side)).unwrap();
    let k_h = 1.0 / (3.0 * (1.0 - 0.25f64 * 0.25));
    let h: f64 = 1.0 - r;
    let f = k_h * h.powf(1.5) * (1.0 + 1.5 * h);
    // P_ab = F_a r_b / L² with F = f n on j and r = r n: P = f r n⊗n / L².
    let expect = [
        f * r * nx * nx / (side * side),
        f * r * nx * ny / (side * side),
        f * r * ny * nx / (side * side),
        f * r * ny * ny / (side * side),
    ];
    let got = sim.last_observables().stress;
    for k in 0..4 {
        assert!(
            (got[k] - expect[k]).abs() <= 1e-14 * f,
            "{k}: {got:?} vs {expect:?}"
        );
    }
    assert!((sim.last_observables().pressure() - 0.5 * f * r / (side * side)).abs() < 1e-15);
    assert_eq!(sim.last_observables().coordination, 1.0);
}

#[test]
fn square_lattice_under_compression() {
    // n × n square lattice of spacing a < d: every particle has four contacts
    // of overlap 1 − a. Per particle two bonds, one along x (F_x r_x = f a)
    // and one along y, so P_xx = P_yy = N f a / L² = f / a, P_xy = 0.
    let n = 12;
    let a = 0.98;
    let side = n as f64 * a;
    let mut x = Vec::new();
    let mut y = Vec::new();
    for row in 0..n {
        for col in 0..n {
            x.push((col as f64 + 0.5) * a);
            y.push((row as f64 + 0.5) * a);
        }
    }
    let mut job = elastic_only(n * n);
    job.protocol.skin_d = 0.1;
    job.protocol.target_density = 1.1;
    let mut sim = Simulation::with_structure(&job, Structure::at_rest(x, y, side)).unwrap();
    let k_h = 1.0 / (3.0 * (1.0 - 0.25f64 * 0.25));
    let h: f64 = 1.0 - a;
    let f = k_h * h.powf(1.5) * (1.0 + 1.5 * h);
    let obs = *sim.last_observables();
    let p = f / a;
    assert!(
        (obs.stress[0] - p).abs() < 1e-12 * p,
        "{:?} vs {p}",
        obs.stress
    );
    assert!((obs.stress[3] - p).abs() < 1e-12 * p);
    assert!(obs.stress[1].abs() < 1e-12 * p && obs.stress[2].abs() < 1e-12 * p);
    assert!((obs.coordination - 4.0).abs() < 1e-12);
    // Forces balance on every particle of the perfect lattice: it stays put.
    let mut samples = Vec::new();
    for _ in 0..100 {
        sim.step(&mut samples).unwrap();
    }
    let obs = sim.last_observables();
    assert!((obs.pressure() - p).abs() < 1e-9 * p);
    assert!(obs.kinetic_energy < 1e-20);
}

#[test]
fn stress_of_isotropic_packings_is_isotropic() {
    // Random packings compressed isotropically: the deviatoric stress
    // (P_xx − P_yy)/2 and P_xy average out over seeds. For N = 300 a single
    // packing deviates by a few per cent of p; the mean over 6 seeds must be
    // within 5 % of p, and no single packing beyond 20 %.
    let mut dev = 0.0;
    let mut shear = 0.0;
    let seeds = 6;
    for seed in 1..=seeds {
        let mut job = common::short_job(300, seed);
        job.protocol.target_density = 0.9;
        job.protocol.post_relax_ns = 0.0;
        let (samples, _) = common::run_to_end(&job);
        let s = samples.last().unwrap();
        let d = 0.5 * (s.stress_xx_mpa - s.stress_yy_mpa) / s.pressure_mpa;
        let t = s.stress_xy_mpa / s.pressure_mpa;
        assert!(s.pressure_mpa > 0.0);
        assert!(d.abs() < 0.2 && t.abs() < 0.2, "seed {seed}: {d} {t}");
        dev += d / seeds as f64;
        shear += t / seeds as f64;
    }
    assert!(dev.abs() < 0.05 && shear.abs() < 0.05, "{dev} {shear}");
}
