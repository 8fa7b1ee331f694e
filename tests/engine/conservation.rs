//! Conservation laws of the whole engine (velocity Verlet + all pair laws, MODEL.md §1–2) on
//! small periodic scenes at fixed cell: linear momentum in every law combination, total
//! energy in a conservative scene, and no energy gain in dissipative scenes.
//!
//! The scenes are 10 × 10 jittered square lattices (spacing d, deterministic hash jitter),
//! so that about half the nearest neighbours overlap and the rest sit inside the Hamaker
//! range, with random velocities and spins of order 1e-3 d/T and zero total momentum.

use crate::common;
use sweep::engine::params::JobParams;
use sweep::engine::{Simulation, Structure};

const SIDE_N: usize = 10;
const N: usize = SIDE_N * SIDE_N;
const DT: f64 = 0.04;
/// Moment of inertia of a unit sphere, J = m d²/10 (MODEL.md §1).
const INERTIA: f64 = 0.1;

/// Jittered square lattice of spacing 1 (side 10 d, density 0.785), jitter ±`jitter` per
/// coordinate, velocities ±`speed`, spins ±`speed`, total momentum removed.
fn lattice(seed: u64, jitter: f64, speed: f64) -> Structure {
    common::lattice::jittered(SIDE_N, seed, jitter, speed)
}

#[derive(Clone, Copy, Debug)]
struct Laws {
    elastic: bool,
    viscous: bool,
    friction: bool,
    hamaker: bool,
    bonds: bool,
}

const FULL: Laws = Laws {
    elastic: true,
    viscous: true,
    friction: true,
    hamaker: true,
    bonds: true,
};
const CONSERVATIVE: Laws = Laws {
    elastic: true,
    viscous: false,
    friction: false,
    hamaker: true,
    bonds: false,
};
const ELASTIC_FRICTION: Laws = Laws {
    elastic: true,
    viscous: false,
    friction: true,
    hamaker: false,
    bonds: false,
};
const ELASTIC_VISCOUS: Laws = Laws {
    elastic: true,
    viscous: true,
    friction: false,
    hamaker: false,
    bonds: false,
};

/// A fixed-cell scene: the pre-relaxation phase made long enough never to end.
fn scene(laws: Laws, structure: Structure) -> Simulation {
    scene_dt(laws, structure, DT)
}

fn scene_dt(laws: Laws, structure: Structure, dt: f64) -> Simulation {
    let mut p = JobParams::study(1e-6, 1);
    p.particles = N;
    let l = &mut p.model.laws;
    l.elastic.enabled = laws.elastic;
    l.viscous.enabled = laws.viscous;
    l.friction.enabled = laws.friction;
    l.hamaker.enabled = laws.hamaker;
    l.bonds.enabled = laws.bonds;
    p.protocol.pre_relax_ns = 1e6;
    p.protocol.sampling.pre_relax_interval_ns = 1e4;
    p.protocol.dt_factor = dt;
    let sim = Simulation::with_structure(&p, structure).expect("scene builds");
    assert_eq!(sim.dt(), dt);
    sim
}

/// Mechanical energy: kinetic (translation + rotation) + Hertz + Hamaker potential.
fn energy(sim: &Simulation) -> f64 {
    sim.kinetic_energy() + sim.potential_energy()
}

/// Kinetic energy recomputed from the state: ½ Σ (v² + J ω²) (m = 1).
fn kinetic_from_state(sim: &Simulation) -> f64 {
    let s = sim.state();
    (0..N)
        .map(|k| 0.5 * (s.vx[k] * s.vx[k] + s.vy[k] * s.vy[k] + INERTIA * s.omega[k] * s.omega[k]))
        .sum()
}

/// Elastic energy stored in the tangential springs, Σ ½ c_m a ξ² over touching pairs, with
/// c_m = 4/((2 − ν)(1 + ν)) and a = √h / 2 (MODEL.md §2.3; bonds off, so only contacts).
fn mindlin_energy(sim: &Simulation) -> f64 {
    let nu: f64 = 0.25;
    let c_m = 4.0 / ((2.0 - nu) * (1.0 + nu));
    let s = sim.state();
    let p = &s.pairs;
    let mut e = 0.0;
    for k in 0..p.len() {
        let (i, j) = (p.i[k] as usize, p.j[k] as usize);
        let dx = s.x[j] - s.x[i] + p.image_x[k] * s.side;
        let dy = s.y[j] - s.y[i] + p.image_y[k] * s.side;
        let h = 1.0 - (dx * dx + dy * dy).sqrt();
        if h > 0.0 {
            e += 0.5 * c_m * 0.5 * h.sqrt() * p.tangential[k] * p.tangential[k];
        }
    }
    e
}

/// Total momentum and Σ |m v| (the scale of its rounding error).
fn momentum(sim: &Simulation) -> ([f64; 2], f64) {
    let s = sim.state();
    let scale: f64 = (0..N).map(|k| s.vx[k].abs() + s.vy[k].abs()).sum();
    (sim.momentum(), scale)
}

/// Number of touching pairs now (to check that a scene is doing something).
fn contacts(sim: &Simulation) -> usize {
    let s = sim.state();
    let p = &s.pairs;
    (0..p.len())
        .filter(|&k| {
            let (i, j) = (p.i[k] as usize, p.j[k] as usize);
            let dx = s.x[j] - s.x[i] + p.image_x[k] * s.side;
            let dy = s.y[j] - s.y[i] + p.image_y[k] * s.side;
            dx * dx + dy * dy < 1.0
        })
        .count()
}

// ---------------------------------------------------------------------------------------------
// Linear momentum.
// ---------------------------------------------------------------------------------------------

fn check_momentum(laws: Laws, seed: u64, steps: usize) {
    let mut sim = scene(laws, lattice(seed, 0.03, 1e-3));
    assert!(contacts(&sim) > 50, "the scene has contacts");
    let k0 = sim.kinetic_energy();
    let mut samples = Vec::new();
    let mut worst: f64 = 0.0;
    let mut bonds_seen = 0.0f64;
    let mut slip_seen = false;
    for step in 0..=steps {
        if step > 0 {
            sim.step(&mut samples).expect("stable");
        }
        let (p, scale) = momentum(&sim);
        // Pair forces are added to j and subtracted from i, so Σ F vanishes up to the rounding
        // of the per-particle sums; each half kick and the sum Σ v add ~1e-16 Σ|v|. Over 2e4
        // steps that random walk stays near 1e-15–1e-14 Σ|v| (measured max: 4.3e-15 in the
        // full model); bound 1e-13 Σ|m v|, 20× above it. A force or kick that were not
        // pairwise antisymmetric would leave O(dt Σ|F|) ≈ 1e-6 Σ|v| per step.
        let rel = p[0].abs().max(p[1].abs()) / scale;
        worst = worst.max(rel);
        assert!(
            rel <= 1e-13,
            "{laws:?}: |P| = {:e} at step {step}, Σ|mv| = {scale:e}",
            p[0].abs().max(p[1].abs())
        );
        bonds_seen = bonds_seen.max(sim.last_observables().bonds);
        slip_seen |= sim.state().pairs.tangential.iter().any(|&x| x != 0.0);
    }
    eprintln!("momentum {laws:?}: max |P|/Σ|mv| = {worst:e}");
    // The forces did act: the kinetic energy changed by more than 10 %, and the switchable
    // history-carrying laws that are on were exercised.
    let k = sim.kinetic_energy();
    assert!((k - k0).abs() > 0.1 * k0, "K0 = {k0:e}, K = {k:e}");
    assert_eq!(
        bonds_seen > 0.0,
        laws.bonds,
        "bonds formed iff bonds are on"
    );
    assert_eq!(
        slip_seen, laws.friction,
        "tangential history iff friction is on"
    );
}

#[test]
fn momentum_full_model() {
    check_momentum(FULL, 11, 20_000);
}

#[test]
fn momentum_elastic_friction() {
    check_momentum(ELASTIC_FRICTION, 12, 20_000);
}

#[test]
fn momentum_elastic_viscous() {
    check_momentum(ELASTIC_VISCOUS, 13, 20_000);
}

#[test]
fn momentum_conservative() {
    check_momentum(CONSERVATIVE, 14, 20_000);
}

// ---------------------------------------------------------------------------------------------
// Energy.
// ---------------------------------------------------------------------------------------------

/// What an energy run measured (E includes `extra`, e.g. the tangential springs).
struct EnergyRun {
    e0: f64,
    k0: f64,
    /// max_t (E(t) − E(0)).
    max_rise: f64,
    /// max_t |E(t) − E(0)|.
    max_dev: f64,
    /// Largest E(t) − min_{s ≤ t} E(s): energy regained after any earlier point.
    max_regain: f64,
    last: f64,
    min_k: f64,
    max_k: f64,
}

fn run_energy(sim: &mut Simulation, steps: usize, extra: impl Fn(&Simulation) -> f64) -> EnergyRun {
    let mut samples = Vec::new();
    let e0 = energy(sim) + extra(sim);
    let k0 = sim.kinetic_energy();
    let mut r = EnergyRun {
        e0,
        k0,
        max_rise: 0.0,
        max_dev: 0.0,
        max_regain: 0.0,
        last: e0,
        min_k: k0,
        max_k: k0,
    };
    let mut low = e0;
    for _ in 0..steps {
        sim.step(&mut samples).expect("stable");
        let e = energy(sim) + extra(sim);
        r.max_rise = r.max_rise.max(e - e0);
        r.max_dev = r.max_dev.max((e - e0).abs());
        low = low.min(e);
        r.max_regain = r.max_regain.max(e - low);
        r.last = e;
        let k = sim.kinetic_energy();
        r.min_k = r.min_k.min(k);
        r.max_k = r.max_k.max(k);
    }
    eprintln!(
        "E0 = {:e}, K0 = {:e}, K in [{:e}, {:e}]; in units of K0: max |E − E0| = {:e}, max rise = {:e}, max regain = {:e}, final E − E0 = {:e}",
        r.e0,
        r.k0,
        r.min_k,
        r.max_k,
        r.max_dev / r.k0,
        r.max_rise / r.k0,
        r.max_regain / r.k0,
        (r.last - r.e0) / r.k0
    );
    r
}

/// The scene of the energy tests: jitter ±0.01 d, so the stored Hertz energy is of the order
/// of the initial kinetic energy (K0 ≈ 3.6e-5 E d³) and neither swamps the other.
fn energy_structure(seed: u64) -> Structure {
    lattice(seed, 0.01, 1e-3)
}

#[test]
fn energy_conservative_scene() {
    // Elastic + Hamaker only: a Hamiltonian system; velocity Verlet conserves a shadow
    // energy, so E = K + U only oscillates by O((ω dt)²) with no secular drift.
    let mut sim = scene(CONSERVATIVE, energy_structure(21));
    // kinetic_energy() (the engine's full-step value) recomputed from the state: rounding.
    let k_state = kinetic_from_state(&sim);
    assert!((sim.kinetic_energy() - k_state).abs() <= 1e-14 * k_state);
    let r = run_energy(&mut sim, 100_000, |_| 0.0);
    assert!((sim.kinetic_energy() - kinetic_from_state(&sim)).abs() <= 1e-14 * r.max_k);
    // Measured at dt = 0.04 T over 1e5 steps (4000 T, ~200 contact periods, ~90 list
    // rebuilds): max |E − E0| = 7.3e-5 K0, final E − E0 = −3.0e-5 K0. Bound 2e-4 K0 (~3×).
    // The scene converts ≥ 1 K0 between kinetic and potential energy (checked below), so a
    // force inconsistent with the potential by even 1e-3 (a wrong sign or a missing factor,
    // a shift applied to the force but not to the energy, ...) would exceed it.
    assert!(
        r.max_k - r.min_k > r.k0,
        "energy exchange K: [{:e}, {:e}]",
        r.min_k,
        r.max_k
    );
    assert!(
        r.max_dev <= 2e-4 * r.k0,
        "energy drift {:e} K0 > 2e-4 K0",
        r.max_dev / r.k0
    );

    // The error is the integrator's: halving dt over the same 4000 T divides it by 4
    // (measured ratio 0.250). An error from the force law (energy not conserved by the
    // forces themselves) would not shrink with dt. Accepted ratio: [0.15, 0.4].
    let mut half = scene_dt(CONSERVATIVE, energy_structure(21), 0.5 * DT);
    let r2 = run_energy(&mut half, 200_000, |_| 0.0);
    let ratio = r2.max_dev / r.max_dev;
    assert!((0.15..=0.4).contains(&ratio), "dt² scaling: ratio {ratio}");
}

/// A dissipative scene: E never rises above E(0) + `rise_bound` K0, never regains more than
/// `regain_bound` K0 after any earlier time, and does lose at least half of K0.
fn check_dissipative(laws: Laws, seed: u64, steps: usize, rise_bound: f64, regain_bound: f64) {
    let tangential = laws.friction;
    let mut sim = scene(laws, energy_structure(seed));
    // With friction the Mindlin springs store ½ c_m a ξ² per contact (up to 0.1 K0 here),
    // which potential_energy() does not count: add it, or the ledger would hide energy.
    let extra = |s: &Simulation| if tangential { mindlin_energy(s) } else { 0.0 };
    let r = run_energy(&mut sim, steps, extra);
    assert!(
        r.max_rise <= rise_bound * r.k0,
        "{laws:?}: energy rose by {:e} K0 > {rise_bound:e} K0",
        r.max_rise / r.k0
    );
    assert!(
        r.max_regain <= regain_bound * r.k0,
        "{laws:?}: energy regained {:e} K0 > {regain_bound:e} K0",
        r.max_regain / r.k0
    );
    // The dissipation is real (the check is not vacuous): at least half of K0 is gone.
    assert!(
        r.last < r.e0 - 0.5 * r.k0,
        "{laws:?}: dissipated only {:e} K0",
        (r.e0 - r.last) / r.k0
    );
}

#[test]
fn energy_viscous_scene_never_gains() {
    // Viscous normal partner only (+ Hamaker in the second scene). The viscous power
    // −A f_e'(h) ḣ² ≤ 0 removes more energy per step than the integrator's oscillation
    // (≤ 7e-5 K0 in the conservative scene) puts back: measured rise and regain exactly 0 in
    // both scenes, so E(t) ≤ E(0) (1 + 1e-9) holds with |E(0)| ~ K0: bound 1e-9 K0 for both.
    // Rounding of the energy sums is ~1e-16 of the terms, far below. Measured final E − E0:
    // −1.44 K0 and −0.72 K0.
    check_dissipative(ELASTIC_VISCOUS, 31, 50_000, 1e-9, 1e-9);
    let with_attraction = Laws {
        hamaker: true,
        ..ELASTIC_VISCOUS
    };
    check_dissipative(with_attraction, 32, 50_000, 1e-9, 1e-9);
}

/// Largest E(t) − E(0) (tangential springs included) over the first 16 T at time step `dt`.
fn early_rise(laws: Laws, seed: u64, dt: f64) -> f64 {
    let mut sim = scene_dt(laws, energy_structure(seed), dt);
    let ledger = |s: &Simulation| energy(s) + mindlin_energy(s);
    let e0 = ledger(&sim);
    let mut samples = Vec::new();
    let mut rise: f64 = 0.0;
    for _ in 0..(16.0 / dt).round() as usize {
        sim.step(&mut samples).expect("stable");
        rise = rise.max(ledger(&sim) - e0);
    }
    rise
}

#[test]
fn energy_friction_scene_never_gains() {
    // Friction without viscosity: Coulomb sliding is the only dissipation. Before the first
    // contacts slide the ledger (with the Mindlin springs) is conservative, and velocity
    // Verlet's oscillation shows: measured max rise 8.3e-7 K0 at step 2, then E falls by
    // 4.1 K0. That rise is the integrator's: halving dt divides it by 4 (measured 0.25,
    // checked below within [0.15, 0.4]). Bounds: rise and regain ≤ 1e-5 K0 (12× the
    // measured 8.3e-7; still 7× below the conservative scene's oscillation of 7e-5 K0).
    check_dissipative(ELASTIC_FRICTION, 41, 50_000, 1e-5, 1e-5);
    let full_dt = early_rise(ELASTIC_FRICTION, 41, DT);
    let half_dt = early_rise(ELASTIC_FRICTION, 41, 0.5 * DT);
    let ratio = half_dt / full_dt;
    assert!(
        (0.15..=0.4).contains(&ratio),
        "early rise ∝ dt²: ratio {ratio}"
    );
    // Every law but the bonds (whose springs the ledger does not hold): with viscosity the
    // energy again never rises (measured rise and regain exactly 0): bound 1e-9 K0.
    let all_but_bonds = Laws {
        bonds: false,
        ..FULL
    };
    check_dissipative(all_but_bonds, 42, 50_000, 1e-9, 1e-9);
}
