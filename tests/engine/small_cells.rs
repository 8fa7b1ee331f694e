//! The smallest periodic cells (issue 15): N = 2 and 3, where a particle
//! touches the periodic image of another, against closed forms; every image
//! is counted exactly once. A cell smaller than twice the interaction range
//! (where one pair would meet through two images) is refused with the reason.

use sweep::engine::params::JobParams;
use sweep::engine::{Simulation, Structure};

/// A fixed cell of side `side` with the elastic law only (plain Hertz when
/// `plain`), time step `dt` T.
fn scene(structure: Structure, plain: bool, dt: f64) -> Result<Simulation, String> {
    let mut p = JobParams::study(1e-6, 1);
    p.particles = structure.x.len();
    let l = &mut p.model.laws;
    l.viscous.enabled = false;
    l.friction.enabled = false;
    l.hamaker.enabled = false;
    l.bonds.enabled = false;
    if plain {
        l.elastic.c_h = 0.0;
    }
    p.protocol.pre_relax_ns = 1e6;
    p.protocol.sampling.pre_relax_interval_ns = 1e4;
    p.protocol.dt_factor = dt;
    let n = structure.x.len() as f64;
    let density = n * std::f64::consts::FRAC_PI_4 / (structure.side * structure.side);
    p.protocol.target_density = 1.01 * density;
    Simulation::with_structure(&p, structure).map_err(|e| e.to_string())
}

#[test]
fn two_particles_touching_through_the_boundary_feel_one_hertz_force() {
    // x = 0.2 and 2.21 in a cell of 3 d: 2.01 apart directly, 0.99 through
    // the boundary. The force is f_e(h = 0.01) once, pushing them apart
    // through the boundary, and the stress is f r / L² (xx) once.
    let side = 3.0;
    let s = Structure::at_rest(vec![0.2, 2.21], vec![1.5, 1.5], side);
    let sim = scene(s, false, 0.04).expect("scene builds");
    let h: f64 = 0.01;
    let r = 1.0 - h;
    let f = sim.coefficients().hertz.force(h, h.sqrt());
    let st = sim.state();
    // Particle 0 sits just right of particle 1's image: pushed +x.
    assert!(
        (st.fx[0] - f).abs() <= 1e-12 * f,
        "fx0 {} against {f}",
        st.fx[0]
    );
    assert_eq!(st.fx[1], -st.fx[0]);
    assert_eq!((st.fy[0], st.fy[1]), (0.0, 0.0));
    let stress = sim.last_observables().stress;
    let expected = f * r / (side * side);
    assert!(
        (stress[0] - expected).abs() <= 1e-12 * expected,
        "σ_xx {} against {expected}",
        stress[0]
    );
    assert!(stress[3].abs() <= 1e-15 * expected);
    assert_eq!(
        sim.last_observables().coordination,
        1.0,
        "one contact, 2·1/2"
    );
}

#[test]
fn a_head_on_collision_through_the_boundary_has_the_hertz_contact_time() {
    // Plain Hertz F = K h^{3/2}, reduced mass m/2, approach speed v: the
    // largest overlap is (5 m_eff v²/(4K))^{2/5} and the contact lasts
    // 2.9432 h_max / v (the classical impact of Hertz). The particles meet
    // through the boundary of a 3 d cell.
    let side = 3.0;
    let u = 1e-3;
    let mut s = Structure::at_rest(vec![0.2, 2.2 - 0.05], vec![1.5, 1.5], side);
    s.vx = vec![-u, u];
    let dt = 0.01;
    let mut sim = scene(s, true, dt).expect("scene builds");
    let k = sim.coefficients().hertz.stiffness;
    let v = 2.0 * u;
    let h_max = (5.0 * 0.5 * v * v / (4.0 * k)).powf(0.4);
    let t_c = 2.9432 * h_max / v;
    let mut samples = Vec::new();
    let (mut touching, mut deepest, mut was) = (0usize, 0.0f64, false);
    for _ in 0..(2.0 * (0.05 / v + t_c) / dt) as usize {
        sim.step(&mut samples).expect("stable");
        let o = sim.last_observables();
        if o.max_overlap > 0.0 {
            touching += 1;
            was = true;
        } else if was {
            break;
        }
        deepest = deepest.max(o.max_overlap);
    }
    let measured = touching as f64 * dt;
    eprintln!("contact {measured} T against {t_c} T; h_max {deepest} against {h_max}");
    // One step of resolution (dt/t_c ≈ 0.2 %) and the half-step offsets of
    // Verlet: 1 %.
    assert!((measured / t_c - 1.0).abs() < 0.01, "{measured} vs {t_c}");
    assert!((deepest / h_max - 1.0).abs() < 0.01, "{deepest} vs {h_max}");
    // Elastic: they leave with the speed they came with.
    let st = sim.state();
    assert!((st.vx[0] - u).abs() < 1e-4 * u, "{}", st.vx[0]);
    assert!((st.vx[1] + u).abs() < 1e-4 * u, "{}", st.vx[1]);
}

#[test]
fn a_ring_of_three_closed_through_the_boundary_is_in_balance() {
    // Three particles 0.99 d apart in a cell of 2.97 d: a ring, one of its
    // three contacts through the boundary. Each particle is pushed equally
    // from both sides, and σ_xx = 3 f r / L².
    let side = 2.97;
    let s = Structure::at_rest(vec![0.5, 1.49, 2.48], vec![1.0; 3], side);
    let sim = scene(s, false, 0.04).expect("scene builds");
    let h: f64 = 0.01;
    let f = sim.coefficients().hertz.force(h, h.sqrt());
    let st = sim.state();
    for k in 0..3 {
        assert!(st.fx[k].abs() <= 1e-9 * f, "fx[{k}] = {}", st.fx[k]);
    }
    let expected = 3.0 * f * (1.0 - h) / (side * side);
    let stress = sim.last_observables().stress;
    assert!(
        (stress[0] - expected).abs() <= 1e-9 * expected,
        "σ_xx {} against {expected}",
        stress[0]
    );
    assert_eq!(sim.last_observables().coordination, 2.0);
}

#[test]
fn a_cell_smaller_than_twice_the_range_is_refused() {
    // Side 2 d: the pair would meet through two images at once; the engine
    // counts images once only, so it refuses the cell and says why.
    let s = Structure::at_rest(vec![0.5, 1.5], vec![1.0, 1.0], 2.0);
    let err = scene(s, false, 0.04).expect_err("refused");
    assert!(err.contains("twice the neighbour range"), "{err}");
}
