//! The energy ledger (src/engine/ledger.rs): W = (E − E₀) + D closes in
//! conservative, viscous, frictional and bonded scenes, its imbalance shrinks
//! with dt at the integrator's order where the forces are smooth, and it
//! survives checkpoints bit for bit.
//!
//! Scenes: 10 × 10 jittered lattices at fixed cell (about half the nearest
//! neighbours overlap, the rest sit in the Hamaker range) with random
//! velocities and spins of 1e-3 d/T; and a short compression of 100
//! particles through every phase.

use std::collections::HashMap;

use crate::common;
use crate::common::lattice::jittered;
use crate::common::short_job;
use sweep::engine::params::JobParams;
use sweep::engine::Simulation;

const SIDE_N: usize = 10;
const N: usize = SIDE_N * SIDE_N;
const DT: f64 = 0.04;

/// Which laws a scene has, by name.
fn laws(p: &mut JobParams, set: &str) {
    let l = &mut p.model.laws;
    let (e, v, f, h, b) = match set {
        "conservative" => (true, false, false, true, false),
        "viscous" => (true, true, false, true, false),
        "frictional" => (true, false, true, false, false),
        "frictional viscous" => (true, true, true, true, false),
        "bonded" => (true, true, true, true, true),
        other => panic!("unknown scene {other}"),
    };
    l.elastic.enabled = e;
    l.viscous.enabled = v;
    l.friction.enabled = f;
    l.hamaker.enabled = h;
    l.bonds.enabled = b;
}

/// A fixed-cell scene (pre-relaxation long enough never to end).
fn scene(set: &str, seed: u64, dt: f64, tweak: impl Fn(&mut JobParams)) -> Simulation {
    let mut p = JobParams::study(1e-6, 1);
    p.particles = N;
    laws(&mut p, set);
    p.protocol.pre_relax_ns = 1e6;
    p.protocol.sampling.pre_relax_interval_ns = 1e4;
    p.protocol.dt_factor = dt;
    tweak(&mut p);
    Simulation::with_structure(&p, jittered(SIDE_N, seed, 0.03, 1e-3)).expect("scene builds")
}

/// What a run of `time` T showed: the largest |imbalance| on the way, and
/// at the end the energy dissipated, the work, and the scale of the
/// relative imbalance.
#[derive(Debug)]
struct Run {
    worst: f64,
    dissipated: f64,
    slip: f64,
    breakage: f64,
    kinetic0: f64,
}

fn run(sim: &mut Simulation, time: f64) -> Run {
    let kinetic0 = sim.kinetic_energy();
    let steps = (time / sim.dt()).round() as usize;
    let mut samples = Vec::new();
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        sim.step(&mut samples).expect("stable");
        worst = worst.max(sim.ledger().imbalance(&sim.held()).abs());
    }
    let l = sim.ledger();
    Run {
        worst,
        dissipated: l.dissipated(),
        slip: l.slip.value(),
        breakage: l.breakage.value(),
        kinetic0,
    }
}

#[test]
fn conservative_scene_balance_is_energy_conservation_at_second_order() {
    // Hertz + Hamaker at fixed cell: no work, no dissipation, so the
    // imbalance is −(E − E₀): velocity Verlet's O((ω dt)²) oscillation.
    let mut sim = scene("conservative", 11, DT, |_| {});
    let full = run(&mut sim, 200.0);
    let mut sim = scene("conservative", 11, 0.5 * DT, |_| {});
    let half = run(&mut sim, 200.0);
    eprintln!("conservative: {full:?}, {half:?}");
    assert_eq!(full.dissipated, 0.0, "nothing dissipates");
    // Measured 2.8e-3 K0 at dt = 0.04 T; bound 1e-2 K0.
    assert!(
        full.worst < 1e-2 * full.kinetic0,
        "imbalance {:e} against K0 {:e}",
        full.worst,
        full.kinetic0
    );
    let ratio = half.worst / full.worst;
    assert!((0.15..=0.4).contains(&ratio), "dt² scaling: ratio {ratio}");
}

#[test]
fn viscous_scene_closes_at_second_order() {
    let mut sim = scene("viscous", 12, DT, |_| {});
    let full = run(&mut sim, 200.0);
    let mut sim = scene("viscous", 12, 0.5 * DT, |_| {});
    let half = run(&mut sim, 200.0);
    eprintln!("viscous: {full:?}, {half:?}");
    assert!(full.dissipated > 0.1 * full.kinetic0, "the dashpots worked");
    assert!(
        full.worst < 1e-2 * full.dissipated,
        "imbalance {:e} against D {:e}",
        full.worst,
        full.dissipated
    );
    let ratio = half.worst / full.worst;
    assert!((0.15..=0.4).contains(&ratio), "dt² scaling: ratio {ratio}");
}

#[test]
fn frictional_scenes_close() {
    for set in ["frictional", "frictional viscous"] {
        let mut sim = scene(set, 13, DT, |_| {});
        let r = run(&mut sim, 200.0);
        eprintln!("{set}: {r:?}");
        assert!(r.slip > 0.0, "{set}: contacts slid");
        assert!(
            r.worst < 2e-2 * r.dissipated,
            "{set}: imbalance {:e} against D {:e}",
            r.worst,
            r.dissipated
        );
    }
}

#[test]
fn bonded_scene_with_breakage_closes() {
    // Weak bonds (σ_b = 0.05 GPa) break under the lattice's agitation.
    let mut sim = scene("bonded", 14, DT, |p| p.model.laws.bonds.strength_gpa = 0.05);
    let r = run(&mut sim, 200.0);
    eprintln!("bonded: {r:?}");
    assert!(r.breakage > 0.0, "bonds broke");
    assert!(
        r.worst < 2e-2 * r.dissipated,
        "imbalance {:e} against D {:e}",
        r.worst,
        r.dissipated
    );
}

#[test]
fn a_compression_job_balances_its_work() {
    let job = short_job(100, 1);
    let mut sim = Simulation::new(&job).expect("job starts");
    let mut samples = Vec::new();
    sim.run_to_end(&mut samples).expect("job runs");
    let last = samples.last().expect("samples").ledger;
    let relative = sim.ledger().relative_imbalance(&sim.held());
    eprintln!("compression: {last:?}, relative imbalance {relative:e}");
    assert!(last.work_zj > 0.0, "the compression did work");
    assert!(
        last.viscous_zj > 0.0 && last.slip_zj > 0.0,
        "the dashpots and friction took energy"
    );
    // The imbalance of a frictional compression is the tangential springs'
    // stiffening (see the last test): measured −1.29 % of W here; bound 3 %.
    assert!(relative.abs() < 3e-2, "relative imbalance {relative:e}");
    // Every sample's columns add up: W − ΔE − D = imbalance, with E₀ the
    // same for all of them.
    let e0 = |s: &sweep::engine::Sample| {
        let l = s.ledger;
        let held = l.held_kinetic_zj
            + l.held_normal_zj
            + l.held_tangential_zj
            + l.held_bond_zj
            + l.held_hamaker_zj;
        held - l.work_zj + l.viscous_zj + l.slip_zj + l.breakage_zj + l.imbalance_zj
    };
    let first = e0(&samples[0]);
    for s in &samples {
        assert!(
            (e0(s) - first).abs() <= 1e-9 * first.abs().max(last.work_zj),
            "E0 {} against {first} at step {}",
            e0(s),
            s.step
        );
    }
}

#[test]
fn the_ledger_survives_a_checkpoint_bit_for_bit() {
    let job = short_job(100, 2);
    let mut straight = Simulation::new(&job).expect("job starts");
    let mut samples = Vec::new();
    straight.run_to_end(&mut samples).expect("job runs");

    let mut first = Simulation::new(&job).expect("job starts");
    let mut resumed_samples = Vec::new();
    first.run(1500, &mut resumed_samples).expect("runs");
    let bytes = first.checkpoint();
    let mut resumed = Simulation::restore(&job, &bytes).expect("restores");
    resumed.run_to_end(&mut resumed_samples).expect("job runs");
    assert_eq!(resumed.ledger(), straight.ledger());
    assert!(common::same_samples(&samples, &resumed_samples));

    // A checkpoint of the format before the ledger (magic SWEEPCK3, the
    // state only) restores, and its ledger counts from the checkpoint's step.
    let ledger = bincode::serde::encode_to_vec(first.ledger(), bincode::config::standard())
        .expect("encodes");
    let mut old = bytes[..bytes.len() - ledger.len()].to_vec();
    old[..8].copy_from_slice(b"SWEEPCK3");
    let mut from_old = Simulation::restore(&job, &old).expect("format 3 restores");
    assert_eq!(from_old.ledger().since_step, first.state().step);
    assert_eq!(from_old.ledger().work.value(), 0.0);
    let mut rest = Vec::new();
    from_old.run_to_end(&mut rest).expect("job runs");
    assert_eq!(
        from_old.state_hash(),
        straight.state_hash(),
        "same trajectory"
    );
    let relative = from_old.ledger().relative_imbalance(&from_old.held());
    assert!(relative.abs() < 3e-2, "relative imbalance {relative:e}");
}

/// The stiffening of the springs over one step, computed independently of
/// the engine from the pair lists before and after it: ½ Δk_t ξ² for every
/// pair in contact at both ends (k_t = c_m a, a_e for a bond), and ½ Δk_r θ²
/// for every bond (k_r ∝ a_e³). No force pays for it: a spring that
/// stiffens at fixed stretch gains energy from nowhere.
fn stiffening(sim: &Simulation, before: &HashMap<(u32, u32), (f64, f64, f64, f64)>) -> f64 {
    let mut e = 0.0;
    for (key, (k_t, k_r, _, _)) in springs(sim) {
        if let Some(&(k_t0, k_r0, xi0, theta0)) = before.get(&key) {
            e += 0.5 * (k_t - k_t0) * xi0 * xi0 + 0.5 * (k_r - k_r0) * theta0 * theta0;
        }
    }
    e
}

/// Per pair in contact: (k_t, k_r, ξ, θ_r).
fn springs(sim: &Simulation) -> HashMap<(u32, u32), (f64, f64, f64, f64)> {
    let c = sim.coefficients();
    let s = sim.state();
    let p = &s.pairs;
    let mut out = HashMap::new();
    for k in 0..p.len() {
        let (i, j) = (p.i[k] as usize, p.j[k] as usize);
        let dx = s.x[j] - s.x[i] + p.image_x[k] * s.side;
        let dy = s.y[j] - s.y[i] + p.image_y[k] * s.side;
        let h = 1.0 - (dx * dx + dy * dy).sqrt();
        let bonded = c.laws.bonds && p.bond[k] == 1;
        if h <= 0.0 && !bonded {
            continue;
        }
        let a = 0.5 * h.max(0.0).sqrt();
        let a_e = a.max(c.bond.neck_radius);
        let (arm, k_r) = if bonded {
            (a_e, c.bond.flexure_stiffness(a_e))
        } else {
            (a, 0.0)
        };
        out.insert(
            (p.i[k], p.j[k]),
            (c.mindlin.c_m * arm, k_r, p.tangential[k], p.rotation[k]),
        );
    }
    out
}

#[test]
fn the_imbalance_of_a_frictional_compression_is_the_springs_stiffening() {
    // Incremental Mindlin with k_t = c_m a is not conservative: when the
    // overlap grows at fixed ξ, ½ ξ² Δk_t appears that no force paid for.
    // Summed step by step from the pair lists (an independent computation),
    // it accounts for the ledger's imbalance: W + S = ΔE + D.
    let job = short_job(100, 1);
    let mut sim = Simulation::new(&job).expect("job starts");
    let mut samples = Vec::new();
    let mut stiffened = 0.0;
    while !sim.is_done() {
        let before = springs(&sim);
        sim.step(&mut samples).expect("stable");
        stiffened += stiffening(&sim, &before);
    }
    let held = sim.held();
    let l = sim.ledger();
    let imbalance = l.imbalance(&held);
    let work = l.work.value();
    let closed = imbalance + stiffened;
    eprintln!(
        "W {work:e}, imbalance {imbalance:e} ({:.3} %), stiffening {stiffened:e}, left {closed:e} ({:.3} %)",
        100.0 * imbalance / work,
        100.0 * closed / work
    );
    assert!(stiffened > 0.0, "the springs stiffened under compression");
    // Measured: imbalance −1.30 % of W, stiffening +1.00 %, left −0.29 %
    // (the rest is the dashpots' first-order quadrature and bond breaks
    // resolved by a single step: docs/MODEL.md §7). Bound: a third left.
    assert!(
        closed.abs() < imbalance.abs() / 3.0,
        "the stiffening leaves {closed:e} of {imbalance:e}"
    );
}
