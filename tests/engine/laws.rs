//! Two-particle checks of every interaction law of MODEL.md §2 (and the derived values of §6)
//! against closed forms recomputed here from the spec, independently of the engine's helpers.
//!
//! Reduced units throughout: d = m = E = 1, time T. Every expected value is computed in this
//! file from the material constants of MODEL.md §1–2; the engine is only asked for the force,
//! torque and history it produces for a hand-built pair list of one pair.

use sweep::engine::contact::hamaker::{sphere_energy, sphere_force};
use sweep::engine::contact::Coefficients;
use sweep::engine::forces::{compute, Kinematics, Loads, PairStats, PairStep};
use sweep::engine::neighbor::PairList;
use sweep::engine::params::{JobParams, ModelParams};
use sweep::engine::units::Units;
use sweep::engine::{Simulation, Structure};

// ---------------------------------------------------------------------------------------------
// Material constants and closed forms of MODEL.md, written out here (not taken from src/).
// ---------------------------------------------------------------------------------------------

const NU: f64 = 0.25;
const YOUNG_PA: f64 = 382e9;
const RHO: f64 = 3990.0;
const D_M: f64 = 10e-9;
const ETA: f64 = 0.001;
const MU: f64 = 0.5;
const A_H_J: f64 = 15.2e-20;
const DELTA0_D: f64 = 0.04; // δ₀ = 0.4 nm = 0.04 d
const S_C: f64 = 0.5;
const A_B: f64 = 0.05;
const SIGMA_B_GPA: f64 = 5.0;
/// Moment of inertia of a unit sphere, J = m d²/10.
const INERTIA: f64 = 0.1;
const DT: f64 = 0.04;

/// K_H = E / (3 (1 − ν²)).
fn k_h() -> f64 {
    1.0 / (3.0 * (1.0 - NU * NU))
}

/// f_e(h) = K_H h^{3/2} (1 + c_H h).
fn f_e(h: f64, c_h: f64) -> f64 {
    k_h() * h.powf(1.5) * (1.0 + c_h * h)
}

/// df_e/dh = K_H (3/2 h^{1/2} + 5/2 c_H h^{3/2}).
fn f_e_prime(h: f64, c_h: f64) -> f64 {
    k_h() * (1.5 * h.sqrt() + 2.5 * c_h * h.powf(1.5))
}

/// Time unit T = (m/(E d))^½ with m = (π/6) ρ d³, seconds.
fn time_unit_s() -> f64 {
    let m = std::f64::consts::PI / 6.0 * RHO * D_M.powi(3);
    (m / (YOUNG_PA * D_M)).sqrt()
}

/// A = (η/3)(1 − ν²)(1 − 2ν)/(E ν²), in units of T.
fn a_visc() -> f64 {
    ETA / 3.0 * (1.0 - NU * NU) * (1.0 - 2.0 * NU) / (YOUNG_PA * NU * NU) / time_unit_s()
}

/// A_H / (E d³).
fn a_h() -> f64 {
    A_H_J / (YOUNG_PA * D_M.powi(3))
}

/// Unshifted Hamaker force magnitude A_H/(6 r³ (r² − 1)²).
fn f_a(r: f64) -> f64 {
    a_h() / (6.0 * r.powi(3) * (r * r - 1.0).powi(2))
}

/// Hamaker's sphere–sphere potential U(r) = −(A_H/6)[1/(2(r²−1)) + 1/(2r²) + ln(1 − 1/r²)].
fn u_hamaker(r: f64) -> f64 {
    let r2 = r * r;
    -a_h() / 6.0 * (1.0 / (2.0 * (r2 - 1.0)) + 1.0 / (2.0 * r2) + (1.0 - 1.0 / r2).ln())
}

/// Force on j along n from the (capped, shifted, cut) Hamaker law: −(f_a(max(r, 1+δ₀)) − f_a(1+s_c)).
fn hamaker_normal(r: f64) -> f64 {
    if r >= 1.0 + S_C {
        0.0
    } else {
        -(f_a(r.max(1.0 + DELTA0_D)) - f_a(1.0 + S_C))
    }
}

/// c_m = 4 / ((2 − ν)(1 + ν)).
fn c_m() -> f64 {
    4.0 / ((2.0 - NU) * (1.0 + NU))
}

/// k_b = a_b / (1 − ν²).
fn k_b() -> f64 {
    A_B / (1.0 - NU * NU)
}

/// k_r = (2/3) a_e³ / (1 − ν²).
fn k_r(a_e: f64) -> f64 {
    2.0 / 3.0 * a_e.powi(3) / (1.0 - NU * NU)
}

/// σ_b / E.
fn sigma_b() -> f64 {
    SIGMA_B_GPA / 382.0
}

// ---------------------------------------------------------------------------------------------
// Two-particle harness.
// ---------------------------------------------------------------------------------------------

/// The default model with the given laws switched on.
fn model(elastic: bool, viscous: bool, friction: bool, hamaker: bool, bonds: bool) -> ModelParams {
    let mut m = JobParams::study(1e-6, 1).model;
    m.laws.elastic.enabled = elastic;
    m.laws.viscous.enabled = viscous;
    m.laws.friction.enabled = friction;
    m.laws.hamaker.enabled = hamaker;
    m.laws.bonds.enabled = bonds;
    m
}

fn coeffs(
    elastic: bool,
    viscous: bool,
    friction: bool,
    hamaker: bool,
    bonds: bool,
) -> Coefficients {
    Coefficients::new(&model(elastic, viscous, friction, hamaker, bonds))
}

/// A pair list holding the single pair (0, 1), same image, with the given history.
fn one_pair(xi: f64, bond: u8, theta: f64) -> PairList {
    PairList {
        i: vec![0],
        j: vec![1],
        image_x: vec![0.0],
        image_y: vec![0.0],
        tangential: vec![xi],
        bond: vec![bond],
        rotation: vec![theta],
        far: Default::default(),
    }
}

/// Direction of the pair: an oblique angle so that both components of every vector matter.
const ANGLE: f64 = 0.7;

fn normal() -> [f64; 2] {
    [ANGLE.cos(), ANGLE.sin()]
}

fn tangent() -> [f64; 2] {
    let n = normal();
    [-n[1], n[0]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Two particles: i at (3, 4), j at distance r along n; velocities and spins as given.
#[derive(Clone, Copy)]
struct Scene {
    r: f64,
    vi: [f64; 2],
    vj: [f64; 2],
    omega: [f64; 2],
}

impl Scene {
    fn at(r: f64) -> Self {
        Scene {
            r,
            vi: [0.0; 2],
            vj: [0.0; 2],
            omega: [0.0; 2],
        }
    }
}

struct Out {
    fi: [f64; 2],
    fj: [f64; 2],
    torque: [f64; 2],
    stats: PairStats,
}

impl Out {
    /// Component of the force on j along n.
    fn normal(&self) -> f64 {
        dot(self.fj, normal())
    }
    /// f_t as MODEL.md defines it: the force on j is −f_t t.
    fn f_t(&self) -> f64 {
        -dot(self.fj, tangent())
    }
}

fn eval_with(c: &Coefficients, strain_rate: f64, s: &Scene, pairs: &mut PairList) -> Out {
    let n = normal();
    let x = [3.0, 3.0 + s.r * n[0]];
    let y = [4.0, 4.0 + s.r * n[1]];
    let vx = [s.vi[0], s.vj[0]];
    let vy = [s.vi[1], s.vj[1]];
    let (mut fx, mut fy, mut tq) = ([7.0; 2], [7.0; 2], [7.0; 2]); // overwritten by compute
    let stats = compute(
        c,
        &PairStep {
            history_dt: DT,
            strain_rate,
            side: 100.0,
            bonds_form: true,
        },
        &Kinematics {
            x: &x,
            y: &y,
            vx: &vx,
            vy: &vy,
            omega: &s.omega,
        },
        pairs,
        &mut Loads {
            fx: &mut fx,
            fy: &mut fy,
            torque: &mut tq,
            sums: &mut Default::default(),
        },
    );
    Out {
        fi: [fx[0], fy[0]],
        fj: [fx[1], fy[1]],
        torque: tq,
        stats,
    }
}

fn eval(c: &Coefficients, s: &Scene) -> Out {
    eval_with(c, 0.0, s, &mut one_pair(0.0, 0, 0.0))
}

#[track_caller]
fn assert_rel(actual: f64, expected: f64, rel: f64, what: &str) {
    let err = (actual - expected).abs();
    assert!(
        err <= rel * expected.abs(),
        "{what}: got {actual:e}, expected {expected:e} (rel err {:e} > {rel:e})",
        err / expected.abs()
    );
}

#[track_caller]
fn assert_third_law(o: &Out) {
    // Exact: the kernel adds the same f to j and subtracts it from i (fresh buffers).
    assert_eq!(o.fi[0], -o.fj[0], "Newton's third law, x");
    assert_eq!(o.fi[1], -o.fj[1], "Newton's third law, y");
}

// ---------------------------------------------------------------------------------------------
// 1. Elastic repulsion, modified Hertz law.
// ---------------------------------------------------------------------------------------------

fn check_hertz(c_h: f64) {
    let mut m = model(true, false, false, false, false);
    m.laws.elastic.c_h = c_h;
    let c = Coefficients::new(&m);
    // K_H recomputed: 1/(3 · 0.9375) = 0.35556 (rel 1e-14: same formula, rounding only).
    assert_rel(c.hertz.stiffness, k_h(), 1e-14, "K_H");
    for &h in &[1e-5, 1e-4, 1e-3, 8.53e-4, 0.01, 0.03, 0.05, 0.1, 0.2] {
        let o = eval(&c, &Scene::at(1.0 - h));
        // r = 1 − h is rounded to a double, so the overlap the kernel sees differs from h by
        // ≤ 1e-16; relative to h ≥ 1e-5 that is ≤ 1e-11 in h and 1.5e-11 in f: tolerance 1e-10.
        assert_rel(
            o.normal(),
            f_e(h, c_h),
            1e-10,
            &format!("Hertz force, h = {h}, c_H = {c_h}"),
        );
        // Purely normal: the tangential component is rounding of the projection only.
        assert!(o.f_t().abs() <= 1e-15 * o.normal(), "no tangential force");
        assert_eq!(o.torque, [0.0, 0.0], "no torque without friction or bonds");
        assert_third_law(&o);
        assert_eq!(o.stats.contacts, 1);
        assert_rel(o.stats.max_overlap, h, 1e-10, "max overlap");
        // Virial Σ F_a r_b = f (1 − h) n_a n_b (rel 1e-10 as above).
        let n = normal();
        let f = f_e(h, c_h) * (1.0 - h);
        assert_rel(o.stats.virial[0], f * n[0] * n[0], 1e-10, "virial xx");
        assert_rel(o.stats.virial[1], f * n[0] * n[1], 1e-10, "virial xy");
        assert_rel(o.stats.virial[2], f * n[1] * n[0], 1e-10, "virial yx");
        assert_rel(o.stats.virial[3], f * n[1] * n[1], 1e-10, "virial yy");
    }
    // No contact, no force (exactly).
    for &s in &[0.0, 1e-9, 0.01] {
        let o = eval(&c, &Scene::at(1.0 + s));
        assert_eq!(
            (o.fj, o.stats.contacts),
            ([0.0, 0.0], 0),
            "no force at gap {s}"
        );
    }
}

#[test]
fn hertz_plain() {
    check_hertz(0.0);
}

#[test]
fn hertz_modified() {
    check_hertz(1.5);
}

#[test]
fn hertz_energy_derivative_is_the_force() {
    // The engine's stored elastic energy must integrate the closed-form force: central
    // difference of `Hertz::energy` with step δ = 1e-3 h. Truncation error (δ²/6) f''/f ~ 1e-7
    // relative, rounding ~1e-16/1e-3 = 1e-13: tolerance 1e-6.
    for &c_h in &[0.0, 1.5] {
        let mut m = model(true, false, false, false, false);
        m.laws.elastic.c_h = c_h;
        let c = Coefficients::new(&m);
        for &h in &[1e-4, 1e-3, 0.01, 0.05, 0.1] {
            let d = 1e-3 * h;
            let deriv = (c.hertz.energy(h + d) - c.hertz.energy(h - d)) / (2.0 * d);
            assert_rel(deriv, f_e(h, c_h), 1e-6, &format!("dU/dh at h = {h}"));
        }
        assert_eq!(c.hertz.energy(0.0), 0.0);
        assert_eq!(c.hertz.energy(-0.1), 0.0);
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Viscous partner of the normal force.
// ---------------------------------------------------------------------------------------------

#[test]
fn viscous_constant_matches_model() {
    let c = coeffs(true, true, false, false, false);
    // Same formula from the SI constants: rounding only (rel 1e-12).
    assert_rel(c.viscous.time, a_visc(), 1e-12, "A in T");
    // MODEL.md §6: A = 6.5445e−15 s = 0.0088496 T (5 significant digits: rel 1e-4).
    assert_rel(a_visc() * time_unit_s(), 6.5445e-15, 1e-4, "A in s (§6)");
    assert_rel(c.viscous.time, 0.0088496, 1e-4, "A in T (§6)");
    // Off: the constant is zero, so no viscous partner can leak in.
    assert_eq!(coeffs(true, false, true, false, false).viscous.time, 0.0);
}

#[test]
fn viscous_normal_force_at_prescribed_approach_speed() {
    let c_h = 1.5;
    let c = coeffs(true, true, false, false, false);
    let a = a_visc();
    let n = normal();
    let t = tangent();
    for &h in &[1e-3, 0.01, 0.05] {
        for &u in &[1e-3, -1e-3, 0.02, -0.05] {
            // j moves toward i at speed u (ḣ = u), plus a tangential slip that must not matter
            // for the normal force; i moves too, so only the relative velocity counts.
            let base = [0.3e-3, -0.2e-3];
            let slip = 0.7e-3;
            let mut s = Scene::at(1.0 - h);
            s.vi = base;
            s.vj = [
                base[0] - u * n[0] + slip * t[0],
                base[1] - u * n[1] + slip * t[1],
            ];
            let o = eval(&c, &s);
            let expected = f_e(h, c_h) + a * f_e_prime(h, c_h) * u;
            // The viscous part is ≥ 1e-3 of f_e here; rounding of r and of the velocity
            // projection gives ≤ 1e-10 relative.
            assert_rel(
                o.normal(),
                expected,
                1e-10,
                &format!("f_e + f_vn, h = {h}, u = {u}"),
            );
            assert!(o.f_t().abs() <= 1e-15 * o.normal().abs(), "friction is off");
            assert_third_law(&o);
        }
    }
}

#[test]
fn viscous_strain_rate_term() {
    // Zero velocities, imposed affine compression ε̇: ḣ = ε̇ r.
    let c_h = 1.5;
    let c = coeffs(true, true, false, false, false);
    for &h in &[1e-3, 0.02] {
        for &rate in &[1e-3, 2.5e-2, -1e-3] {
            let r = 1.0 - h;
            let mut pairs = one_pair(0.0, 0, 0.0);
            let o = eval_with(&c, rate, &Scene::at(r), &mut pairs);
            let expected = f_e(h, c_h) + a_visc() * f_e_prime(h, c_h) * rate * r;
            assert_rel(
                o.normal(),
                expected,
                1e-10,
                &format!("strain-rate term, h = {h}, ε̇ = {rate}"),
            );
            // And without the viscous law the strain rate has no effect at all.
            let c0 = coeffs(true, false, false, false, false);
            let o0 = eval_with(&c0, rate, &Scene::at(r), &mut one_pair(0.0, 0, 0.0));
            assert_eq!(o0.fj, eval(&c0, &Scene::at(r)).fj, "ε̇ without viscosity");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Hamaker attraction.
// ---------------------------------------------------------------------------------------------

#[test]
fn hamaker_coefficients() {
    let c = coeffs(false, false, false, true, false);
    let h = c.hamaker;
    assert_rel(h.constant, a_h(), 1e-12, "A_H/(E d³)");
    assert_rel(h.min_distance, 1.0 + DELTA0_D, 1e-15, "1 + δ₀");
    assert_rel(h.cutoff, 1.0 + S_C, 1e-15, "1 + s_c");
    assert_rel(h.shift, f_a(1.0 + S_C), 1e-12, "shift = f_a(cutoff)");
    assert_rel(c.cutoff, 1.0 + S_C, 1e-15, "interaction cutoff");
}

#[test]
fn hamaker_force_closed_form_and_cap() {
    let c = coeffs(false, false, false, true, false);
    // Inside the cutoff, above δ₀: the shifted closed form. The force is a difference of two
    // terms; at the largest gap here (0.49) it is still 0.06 of f_a, so cancellation costs
    // ≤ 1e-14 relative; with the rounding of r (≤ 1e-16/0.041 · 53 per d) the tolerance is 1e-10.
    for &s in &[0.041, 0.05, 0.08, 0.1, 0.2, 0.3, 0.4, 0.45, 0.49] {
        let o = eval(&c, &Scene::at(1.0 + s));
        assert_rel(
            o.normal(),
            hamaker_normal(1.0 + s),
            1e-10,
            &format!("Hamaker at gap {s}"),
        );
        assert!(o.normal() < 0.0, "attractive");
        assert!(o.f_t().abs() <= 1e-15 * o.normal().abs());
        assert_third_law(&o);
        assert_eq!(o.stats.contacts, 0, "no contact at a gap");
    }
    // At and below δ₀ (also in overlap, elastic off): constant f_a(1 + δ₀) − shift.
    let capped = -(f_a(1.0 + DELTA0_D) - f_a(1.0 + S_C));
    for &s in &[0.04, 0.039, 0.02, 0.01, 1e-6, 0.0, -0.01, -0.05] {
        let o = eval(&c, &Scene::at(1.0 + s));
        assert_rel(
            o.normal(),
            capped,
            1e-12,
            &format!("capped Hamaker at gap {s}"),
        );
    }
    // Continuity at δ₀ (the cap meets the formula): relative jump across ±1e-10 ≤ 1e-8
    // (slope f'/f ≈ 3/r + 4r/(r²−1) ≈ 53 per d, times 1e-10).
    let below = eval(&c, &Scene::at(1.0 + DELTA0_D - 1e-10)).normal();
    let above = eval(&c, &Scene::at(1.0 + DELTA0_D + 1e-10)).normal();
    assert_rel(above, below, 1e-8, "continuity at δ₀");
}

/// The same pair listed among the far pairs (attraction only, no history)
/// gets the same force, bit for bit, as when it is listed as a possible
/// contact, at every gap of the attraction's range and beyond its cutoff;
/// with every law on.
#[test]
fn far_pairs_get_the_attraction_of_near_pairs_bit_for_bit() {
    let c = coeffs(true, true, true, true, true);
    for &s in &[0.003, 0.02, 0.041, 0.1, 0.3, 0.49, S_C, 0.55] {
        let mut scene = Scene::at(1.0 + s);
        scene.vi = [0.01, -0.02];
        scene.omega = [0.3, -0.1];
        let near = eval(&c, &scene);
        let mut far = PairList::default();
        far.far.i.push(0);
        far.far.j.push(1);
        far.far.image_x.push(0.0);
        far.far.image_y.push(0.0);
        let o = eval_with(&c, 0.0, &scene, &mut far);
        for (a, b) in [(o.fi, near.fi), (o.fj, near.fj)] {
            for k in 0..2 {
                assert_eq!(a[k].to_bits(), b[k].to_bits(), "gap {s}: {a:?} vs {b:?}");
            }
        }
        assert_eq!(o.torque, [0.0, 0.0], "no torque from a far pair");
        assert_eq!(o.stats.virial, near.stats.virial, "virial at gap {s}");
        assert_eq!(o.stats.contacts, 0);
    }
}

#[test]
fn hamaker_cutoff_zero_and_continuous() {
    let c = coeffs(false, false, false, true, false);
    // At and beyond the cutoff: exactly zero (the pair is in the list but out of range).
    for &s in &[S_C, S_C + 1e-12, 0.6, 1.0] {
        let o = eval(&c, &Scene::at(1.0 + s));
        assert_eq!(o.fj, [0.0, 0.0], "zero at gap {s}");
    }
    // Just inside: |f| ≤ |f_a'(r_c)| ε (1 + 1e-3) + rounding of the shift difference
    // (f_a(r_c) · 1e-15). |f_a'| = f_a (3/r + 4r/(r² − 1)) at r_c, computed here.
    let rc = 1.0 + S_C;
    let slope = f_a(rc) * (3.0 / rc + 4.0 * rc / (rc * rc - 1.0));
    for &eps in &[1e-6, 1e-8] {
        let o = eval(&c, &Scene::at(rc - eps));
        let f = o.normal();
        assert!(f <= 0.0, "still attractive just inside the cutoff");
        assert!(
            f.abs() <= slope * eps * 1.001 + 1e-15 * f_a(rc),
            "continuity at the cutoff: |f| = {:e} at ε = {eps:e}, slope·ε = {:e}",
            f.abs(),
            slope * eps
        );
        // And it is the linear approach, not an accidental zero (≥ 0.99 slope·ε at ε = 1e-6).
        if eps == 1e-6 {
            assert!(f.abs() >= 0.99 * slope * eps);
        }
    }
}

#[test]
fn hamaker_sphere_force_is_derivative_of_potential() {
    // The attractive magnitude f_a = dU/dr (the force on j along n is −dU/dr = −f_a).
    // Central differences with δ = 1e-6 (r − 1): truncation (δ²/6) U'''/U' ≲ 1e-11, rounding
    // ε|U|/δ / U' ≲ 1e-9 at the largest r: tolerance 1e-7.
    let c = coeffs(false, false, false, true, false);
    for &r in &[1.02, 1.04, 1.05, 1.1, 1.2, 1.3, 1.45, 2.0] {
        let d = 1e-6 * (r - 1.0);
        let deriv = (u_hamaker(r + d) - u_hamaker(r - d)) / (2.0 * d);
        assert_rel(
            sphere_force(c.hamaker.constant, r),
            deriv,
            1e-7,
            &format!("−dU/dr at r = {r}"),
        );
        assert_rel(f_a(r), deriv, 1e-7, "closed forms agree");
        // The engine's potential is the test's U (rel 1e-12: same expression, rounding).
        assert_rel(
            sphere_energy(c.hamaker.constant, r),
            u_hamaker(r),
            1e-12,
            "U(r)",
        );
    }
}

#[test]
fn hamaker_energy_integrates_the_shifted_capped_force() {
    // The engine's pair energy (used by potential_energy) is zero at the cutoff and its
    // derivative is minus the force on j along n, everywhere inside (cap region included).
    // Central difference δ = 1e-7: truncation ≤ 1e-9 rel away from kinks, rounding
    // ε·|V|/δ ≲ 1e-8 of f: tolerance 1e-6.
    let c = coeffs(false, false, false, true, false);
    let hm = c.hamaker;
    assert_eq!(hm.energy(1.0 + S_C), 0.0);
    assert_eq!(hm.energy(1.7), 0.0);
    for &r in &[0.97, 1.0, 1.02, 1.045, 1.1, 1.3, 1.49] {
        let d = 1e-7;
        let deriv = (hm.energy(r + d) - hm.energy(r - d)) / (2.0 * d);
        assert_rel(
            -deriv,
            hamaker_normal(r),
            1e-6,
            &format!("−dV/dr at r = {r}"),
        );
    }
    // Closed form V(r) = U(r) − U(r_c) + f_a(r_c)(r_c − r) above the cap (rel 1e-9: the
    // difference U(r) − U(r_c) loses ≤ 1e-16·|U|/|V| digits).
    let rc = 1.0 + S_C;
    for &r in &[1.05, 1.1, 1.3] {
        let v = u_hamaker(r) - u_hamaker(rc) + f_a(rc) * (rc - r);
        assert_rel(hm.energy(r), v, 1e-9, &format!("V({r})"));
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Derived values of MODEL.md §6.
// ---------------------------------------------------------------------------------------------

#[test]
fn derived_values_of_section_6() {
    let mut params = JobParams::study(1e-5, 1);
    let u = Units::of(&params.model.material);
    // Table values have 5 significant digits: rel tolerance 1e-4 (≥ half a unit in the 5th).
    assert_rel(u.mass_kg, 2.0892e-21, 1e-4, "m");
    assert_rel(u.time_s, 0.73953e-12, 1e-4, "T");
    assert_rel(u.time_s, time_unit_s(), 1e-14, "T recomputed");
    assert_rel(0.04 * u.time_s, 29.581e-15, 1e-4, "dt");
    assert_rel(1e9 / u.stress_pa, 2.6178e-3, 1e-4, "1 GPa in E");
    // Strain rate of ε = 1e-5 per step: v = 2ε/dt.
    assert_rel(2.0 * 1e-5 / (0.04 * u.time_s), 6.761e8, 1e-3, "v1");

    let c = Coefficients::new(&params.model);
    // Hamaker force at contact, unshifted: 8.8542e−6 E d² = 3.3823e−10 N.
    let fa = sphere_force(c.hamaker.constant, 1.04);
    assert_rel(fa, 8.8542e-6, 1e-4, "f_a(d + δ₀) reduced");
    assert_rel(fa * u.force_n(), 3.3823e-10, 1e-4, "f_a(d + δ₀) in N");
    assert_rel(f_a(1.04), 8.8542e-6, 1e-4, "f_a(d + δ₀) recomputed");

    // Equilibrium overlap, plain Hertz: 8.53e−4 d (3 digits: ± 0.005e−4). §6 balances the
    // UNshifted f_a(d + δ₀): (f_a/K_H)^{2/3} = 8.5276e−4.
    let h_eq_table = (f_a(1.04) / k_h()).powf(2.0 / 3.0);
    assert!(
        (h_eq_table - 8.53e-4).abs() <= 0.005e-4,
        "§6 h_eq = {h_eq_table:e}"
    );
    // The engine balances the force it actually applies, the shifted one,
    // f_e(h_eq) = f_a(1+δ₀) − f_a(1+s_c): 8.5195e−4 (the shift is 1.4e−3 of f_a, so h_eq is
    // 0.95e−3 below the table value). Bisection to full precision: rel 1e-12.
    params.model.laws.elastic.c_h = 0.0;
    let c0 = Coefficients::new(&params.model);
    let h_eq = c0.equilibrium_overlap();
    assert_rel(
        f_e(h_eq, 0.0),
        -hamaker_normal(1.04),
        1e-12,
        "f_e(h_eq) = f_a(δ₀) − shift",
    );
    let shifted = (-hamaker_normal(1.04) / k_h()).powf(2.0 / 3.0);
    assert_rel(h_eq, shifted, 1e-12, "h_eq closed form");
    // The only difference from the table is the cutoff shift: ratio (1 − shift/f_a)^{2/3}.
    let ratio = (1.0 - f_a(1.0 + S_C) / f_a(1.04)).powf(2.0 / 3.0);
    assert_rel(
        h_eq / h_eq_table,
        ratio,
        1e-12,
        "shift explains the difference",
    );
    assert!((h_eq - 8.52e-4).abs() <= 0.005e-4, "engine h_eq = {h_eq:e}");
}

// ---------------------------------------------------------------------------------------------
// 3. Tangential law, linearised Cattaneo–Mindlin with the Coulomb limit.
// ---------------------------------------------------------------------------------------------

#[test]
fn mindlin_coefficients() {
    let c = coeffs(true, false, true, false, false);
    assert_rel(c.mindlin.c_m, c_m(), 1e-15, "c_m");
    assert_eq!(c.mindlin.mu, MU);
}

#[test]
fn mindlin_stiffness_from_imposed_slip() {
    let c_h = 1.5;
    let c = coeffs(true, false, true, false, false);
    let t = tangent();
    for &h in &[1e-3f64, 0.01, 0.04] {
        let a = 0.5 * h.sqrt();
        // Relative tangential velocity w of j for one step: ξ = w dt (well below the Coulomb
        // limit: c_m a w dt ≤ 2e-6 against μ f_e ≥ 5.6e-6).
        for &w in &[1e-3, -1e-3, 5e-4] {
            let mut s = Scene::at(1.0 - h);
            s.vj = [w * t[0], w * t[1]];
            let mut pairs = one_pair(0.0, 0, 0.0);
            let o = eval_with(&c, 0.0, &s, &mut pairs);
            let xi = w * DT;
            assert_rel(pairs.tangential[0], xi, 1e-12, "ξ after one step");
            let ft = c_m() * a * xi;
            assert!(
                ft.abs() < MU * f_e(h, c_h),
                "test stays below the Coulomb limit"
            );
            // r = 1 − h rounding gives ≤ 1e-13 in a: tolerance 1e-10.
            assert_rel(
                o.f_t(),
                ft,
                1e-10,
                &format!("f_t = c_m a ξ, h = {h}, w = {w}"),
            );
            assert_rel(
                o.normal(),
                f_e(h, c_h),
                1e-10,
                "normal force unchanged by friction",
            );
            assert_third_law(&o);
            // Torque d/2 · f_t on both (rel 1e-10 as f_t).
            assert_rel(o.torque[0], 0.5 * ft, 1e-10, "torque on i");
            assert_eq!(o.torque[0], o.torque[1], "same torque on both");
            // Second step at the same velocities: ξ accumulates, f_t doubles.
            let o2 = eval_with(&c, 0.0, &s, &mut pairs);
            assert_rel(pairs.tangential[0], 2.0 * xi, 1e-12, "ξ accumulates");
            assert_rel(o2.f_t(), 2.0 * ft, 1e-10, "f_t after two steps");
        }
        // Spin: ξ̇ = −(ω_i + ω_j)/2 (d = 1).
        let mut s = Scene::at(1.0 - h);
        s.omega = [2e-3, 6e-3];
        let mut pairs = one_pair(0.0, 0, 0.0);
        let o = eval_with(&c, 0.0, &s, &mut pairs);
        let xi = -0.5 * (2e-3 + 6e-3) * DT;
        assert_rel(pairs.tangential[0], xi, 1e-12, "ξ from spins");
        assert_rel(o.f_t(), c_m() * a * xi, 1e-10, "f_t from spins");
    }
}

#[test]
fn mindlin_torque_and_force_reduce_the_slip_rate() {
    // ξ̇ = (v_j − v_i)·t − (ω_i + ω_j)/2; its rate of change from the loads of this step is
    // (F_j − F_i)·t/m − (τ_i + τ_j)/(2J). Both parts must have the sign opposite to ξ̇.
    let c = coeffs(true, false, true, false, false);
    let t = tangent();
    for &(w, spin) in &[
        (1e-3, 0.0),
        (-1e-3, 0.0),
        (0.0, 3e-3),
        (0.0, -3e-3),
        (1e-3, -1e-3),
    ] {
        let mut s = Scene::at(0.99);
        s.vj = [w * t[0], w * t[1]];
        s.omega = [spin, spin];
        let xi_rate = w - spin;
        let o = eval(&c, &s);
        let trans = dot([o.fj[0] - o.fi[0], o.fj[1] - o.fi[1]], t);
        let rot = -(o.torque[0] + o.torque[1]) / (2.0 * INERTIA);
        assert!(
            trans * xi_rate < 0.0,
            "translation opposes slip (w = {w}, ω = {spin})"
        );
        assert!(
            rot * xi_rate < 0.0,
            "rotation opposes slip (w = {w}, ω = {spin})"
        );
        // The torque on each particle is +f_t/2 (rel 1e-12: f_t is recovered here by
        // projecting the force on t, which costs a few ulps).
        assert_rel(o.torque[0], 0.5 * o.f_t(), 1e-12, "τ_i = f_t/2");
        assert_rel(o.torque[1], 0.5 * o.f_t(), 1e-12, "τ_j = f_t/2");
    }
}

#[test]
fn mindlin_coulomb_cut() {
    let c_h = 1.5;
    let c = coeffs(true, false, true, false, false);
    for &h in &[1e-3f64, 0.01, 0.04] {
        let a = 0.5 * h.sqrt();
        let limit = MU * f_e(h, c_h);
        for &xi0 in &[0.1f64, -0.1, 0.02, -0.5] {
            assert!(c_m() * a * xi0.abs() > limit, "test is beyond the limit");
            let mut pairs = one_pair(xi0, 0, 0.0);
            let o = eval_with(&c, 0.0, &Scene::at(1.0 - h), &mut pairs);
            // |f_t| = μ f_e with the sign of ξ; ξ cut back so that c_m a |ξ| = μ f_e.
            assert_rel(
                o.f_t(),
                limit.copysign(xi0),
                1e-10,
                &format!("|f_t| = μ f_e, h = {h}"),
            );
            assert_rel(
                pairs.tangential[0],
                (limit / (c_m() * a)).copysign(xi0),
                1e-10,
                "ξ cut",
            );
            // Once cut, the next step (no motion) is exactly at the limit and stays there.
            let o2 = eval_with(&c, 0.0, &Scene::at(1.0 - h), &mut pairs);
            assert_rel(o2.f_t(), limit.copysign(xi0), 1e-10, "stays at the limit");
        }
    }
}

#[test]
fn mindlin_viscous_partner_only_while_sticking() {
    let c_h = 1.5;
    let c = coeffs(true, true, true, false, false);
    let a_v = a_visc();
    let t = tangent();
    let h: f64 = 0.01;
    let a = 0.5 * h.sqrt();
    let w = 1e-3;
    let mut s = Scene::at(1.0 - h);
    s.vj = [w * t[0], w * t[1]];
    // Sticking: f_t = c_m a (ξ + A ξ̇) with ξ = w dt (normal approach rate is 0).
    let o = eval(&c, &s);
    assert_rel(
        o.f_t(),
        c_m() * a * (w * DT + a_v * w),
        1e-10,
        "sticking f_t with viscosity",
    );
    // Sliding: the viscous part is not added, |f_t| = μ f_e exactly (f_e without f_vn).
    let mut pairs = one_pair(0.1, 0, 0.0);
    let o = eval_with(&c, 0.0, &s, &mut pairs);
    assert_rel(
        o.f_t(),
        MU * f_e(h, c_h),
        1e-10,
        "sliding f_t without viscous part",
    );
}

// ---------------------------------------------------------------------------------------------
// 5. Bonds.
// ---------------------------------------------------------------------------------------------

#[test]
fn bond_coefficients_and_range() {
    let c = coeffs(true, false, false, false, true);
    assert_rel(c.bond.neck_radius, A_B, 1e-15, "a_b");
    assert_rel(c.bond.tension_stiffness, k_b(), 1e-15, "k_b");
    assert_rel(c.bond.strength, sigma_b(), 1e-12, "σ_b");
    assert_rel(c.bond.flexure_stiffness(0.07), k_r(0.07), 1e-14, "k_r");
    // Without attraction the interaction range is the stretch at which tension alone
    // reaches σ_b: k_b s* = σ_b π a_b² (rel 1e-12).
    let s_star = sigma_b() * std::f64::consts::PI * A_B * A_B / k_b();
    assert_rel(c.cutoff, 1.0 + s_star, 1e-12, "cutoff = 1 + s*");
}

#[test]
fn bond_forms_at_contact_only() {
    let c = coeffs(true, false, false, false, true);
    // Free pair at a gap inside the bond range: stays free, no force at all.
    let mut pairs = one_pair(0.0, 0, 0.0);
    let o = eval_with(&c, 0.0, &Scene::at(1.001), &mut pairs);
    assert_eq!((pairs.bond[0], o.fj, o.stats.bonds), (0, [0.0, 0.0], 0));
    // In contact: bonded.
    let o = eval_with(&c, 0.0, &Scene::at(0.999), &mut pairs);
    assert_eq!((pairs.bond[0], o.stats.bonds, o.stats.contacts), (1, 1, 1));
    // Pulled apart below the breaking stretch: holds, tension k_b h (h = −0.001).
    let o = eval_with(&c, 0.0, &Scene::at(1.001), &mut pairs);
    assert_eq!((pairs.bond[0], o.stats.bonds, o.stats.contacts), (1, 1, 1));
    assert_rel(o.normal(), -k_b() * 0.001, 1e-9, "tension after forming");
}

#[test]
fn bond_tension() {
    let c = coeffs(true, false, false, false, true);
    let s_star = sigma_b() * std::f64::consts::PI * A_B * A_B / k_b();
    for &s in &[1e-6, 1e-4, 5e-4, 1e-3, 1.5e-3, 0.99 * s_star] {
        let mut pairs = one_pair(0.0, 1, 0.0);
        let o = eval_with(&c, 0.0, &Scene::at(1.0 + s), &mut pairs);
        // f = k_b h along n, h = −s. r = 1 + s rounding: ≤ 1e-16/1e-6 = 1e-10 relative.
        assert_rel(
            o.normal(),
            -k_b() * s,
            1e-9,
            &format!("bond tension at stretch {s}"),
        );
        assert_third_law(&o);
        assert_eq!((pairs.bond[0], o.stats.bonds), (1, 1), "holds below s*");
    }
}

#[test]
fn bond_flexure_torques() {
    let c = coeffs(true, false, false, false, true);
    // a = 0.025 < a_b (a_e = a_b) and a = 0.1 > a_b (a_e = a).
    for &h in &[0.0025, 0.04] {
        let a_e = (0.5 * f64::sqrt(h)).max(A_B);
        let mut s = Scene::at(1.0 - h);
        s.omega = [-0.004, 0.006]; // ω_j − ω_i = 0.01
        let mut pairs = one_pair(0.0, 0, 0.0);
        for step in 1..=3 {
            let o = eval_with(&c, 0.0, &s, &mut pairs);
            let theta = 0.01 * DT * step as f64;
            assert_rel(pairs.rotation[0], theta, 1e-12, "θ_r = ∫(ω_j − ω_i) dt");
            let m = k_r(a_e) * theta;
            // a from r = 1 − h: rel ≤ 1e-13 in a, 3e-13 in k_r: tolerance 1e-10.
            assert_rel(o.torque[1], -m, 1e-10, &format!("torque on j, h = {h}"));
            assert_rel(o.torque[0], m, 1e-10, &format!("torque on i, h = {h}"));
            // Flexure adds no force: normal force is the Hertz force alone.
            assert_rel(o.normal(), f_e(h, 1.5), 1e-10, "no force from flexure");
            assert_eq!(pairs.bond[0], 1, "still bonded (stress far below σ_b)");
        }
    }
}

#[test]
fn bond_breaks_exactly_at_strength_by_flexure() {
    let c = coeffs(true, false, false, false, true);
    let h = 0.0025; // a_e = a_b
    let area = std::f64::consts::PI * A_B * A_B;
    // 4 k_r θ* / (π a_e³) = σ_b.
    let theta_star = sigma_b() * area * A_B / (4.0 * k_r(A_B));
    // Margin 1e-9 relative, far above the rounding of the stress (~1e-15).
    for &(f, breaks) in &[(1.0 - 1e-9, false), (1.0 + 1e-9, true)] {
        for sign in [1.0, -1.0] {
            let mut pairs = one_pair(0.0, 1, sign * f * theta_star);
            let o = eval_with(&c, 0.0, &Scene::at(1.0 - h), &mut pairs);
            if breaks {
                // Broken while in contact: state 2, rotation history cleared.
                assert_eq!(
                    (pairs.bond[0], pairs.rotation[0], o.stats.bonds),
                    (2, 0.0, 0)
                );
                // A broken bond in contact is an ordinary contact: no flexure next step.
                let o2 = eval_with(&c, 0.0, &Scene::at(1.0 - h), &mut pairs);
                assert_eq!((pairs.bond[0], o2.torque), (2, [0.0, 0.0]));
                // It forms a new bond only after separating and touching again.
                eval_with(&c, 0.0, &Scene::at(1.001), &mut pairs);
                assert_eq!(pairs.bond[0], 0, "separated: free");
                eval_with(&c, 0.0, &Scene::at(1.0 - h), &mut pairs);
                assert_eq!(pairs.bond[0], 1, "touching again: new bond");
            } else {
                assert_eq!((pairs.bond[0], o.stats.bonds), (1, 1), "below σ_b: bonded");
                assert_rel(pairs.rotation[0], sign * f * theta_star, 1e-15, "θ kept");
            }
        }
    }
}

#[test]
fn bond_breaks_exactly_at_strength_by_tension_and_moment() {
    // Hamaker on keeps the cutoff at 1.5 d, so the kernel's stress check (not the range)
    // decides; tension is k_b s (Hamaker does not count as bond tension).
    let c = coeffs(true, false, false, true, true);
    let area = std::f64::consts::PI * A_B * A_B;
    let s_star = sigma_b() * area / k_b();
    for &(f, breaks) in &[(1.0 - 1e-9, false), (1.0 + 1e-9, true)] {
        // Tension alone.
        let mut pairs = one_pair(0.0, 1, 0.0);
        let o = eval_with(&c, 0.0, &Scene::at(1.0 + f * s_star), &mut pairs);
        let state = if breaks { 0 } else { 1 };
        assert_eq!(
            (pairs.bond[0], o.stats.bonds),
            (state, state as u32),
            "tension, f = {f}"
        );
        // Tension stress σ_b/2 (stretch s*/2) plus moment stress f σ_b − σ_b/2, i.e.
        // 4 k_r θ/(π a_b³) = (f − 1/2) σ_b: the sum crosses σ_b exactly at f = 1.
        let theta = (f * sigma_b() - 0.5 * sigma_b()) * area * A_B / (4.0 * k_r(A_B));
        let mut pairs = one_pair(0.0, 1, theta);
        eval_with(&c, 0.0, &Scene::at(1.0 + 0.5 * s_star), &mut pairs);
        assert_eq!(pairs.bond[0], state, "tension + moment, f = {f}");
    }
}

#[test]
fn bond_shear_break_and_no_sliding() {
    // Friction on. A bonded contact does not slide: make μ small and σ_b large so that the
    // Coulomb limit is far below the shear strength, at a > a_b (a_e = a, no ambiguity).
    let mut m = model(true, false, true, false, true);
    m.material.friction_coefficient = 0.05;
    m.laws.bonds.strength_gpa = 50.0;
    let c = Coefficients::new(&m);
    let h: f64 = 0.0144;
    let a = 0.5 * h.sqrt(); // 0.06 > a_b
    let xi = 1e-3;
    let limit = 0.05 * f_e(h, 1.5);
    let elastic = c_m() * a * xi;
    let shear = 2.0 * elastic / (std::f64::consts::PI * a * a);
    assert!(
        elastic > 2.0 * limit && shear < 0.5 * 50.0 / 382.0,
        "test geometry"
    );
    // Bonded: no cut, f_t = c_m a ξ.
    let mut pairs = one_pair(xi, 1, 0.0);
    let o = eval_with(&c, 0.0, &Scene::at(1.0 - h), &mut pairs);
    assert_rel(o.f_t(), elastic, 1e-10, "bonded: no Coulomb cut");
    assert_eq!((pairs.bond[0], pairs.tangential[0]), (1, xi));
    // Broken (state 2) at the same ξ: an ordinary contact that slides.
    let mut pairs = one_pair(xi, 2, 0.0);
    let o = eval_with(&c, 0.0, &Scene::at(1.0 - h), &mut pairs);
    assert_rel(o.f_t(), limit, 1e-10, "broken bond: Coulomb limit");

    // Shear breaking with the defaults: 2 |f_t| / (π a_e²) crossing σ_b at a = 0.1 > a_b.
    let c = coeffs(true, false, true, false, true);
    let h: f64 = 0.04;
    let a = 0.5 * h.sqrt();
    let xi_star = sigma_b() * std::f64::consts::PI * a * a / (2.0 * c_m() * a);
    assert!(
        c_m() * a * xi_star < MU * f_e(h, 1.5),
        "no Coulomb ambiguity"
    );
    for &(f, state) in &[(1.0 - 1e-9, 1u8), (1.0 + 1e-9, 2u8)] {
        let mut pairs = one_pair(f * xi_star, 1, 0.0);
        eval_with(&c, 0.0, &Scene::at(1.0 - h), &mut pairs);
        assert_eq!(pairs.bond[0], state, "shear, f = {f}");
    }
}

// ---------------------------------------------------------------------------------------------
// Law switches: a law that is off contributes exactly nothing.
// ---------------------------------------------------------------------------------------------

/// A touching pair that approaches, slips, and spins relative to each other.
fn busy_scene(r: f64) -> Scene {
    let n = normal();
    let t = tangent();
    let mut s = Scene::at(r);
    s.vj = [-2e-3 * n[0] + 1e-3 * t[0], -2e-3 * n[1] + 1e-3 * t[1]];
    s.omega = [-3e-3, 5e-3];
    s
}

#[test]
fn switches_hamaker_off() {
    // Gap 0.1 d: only Hamaker could act. Everything else on: exactly zero.
    let off = coeffs(true, true, true, false, true);
    let mut pairs = one_pair(0.0, 0, 0.0);
    let o = eval_with(&off, 0.0, &busy_scene(1.1), &mut pairs);
    assert_eq!((o.fj, o.fi, o.torque), ([0.0; 2], [0.0; 2], [0.0; 2]));
    // The same with Hamaker on is the closed form (so the scene does test something).
    let on = coeffs(true, true, true, true, true);
    let o = eval(&on, &busy_scene(1.1));
    assert_rel(o.normal(), hamaker_normal(1.1), 1e-10, "Hamaker on");
    // In contact the difference of full and Hamaker-off forces is the capped attraction:
    // the Hamaker term is 2e-2 of the total here, rounding 1e-16 of the total: rel 1e-12.
    let full = eval(&on, &busy_scene(0.99));
    let no_ham = eval(&off, &busy_scene(0.99));
    let n = normal();
    let diff = [full.fj[0] - no_ham.fj[0], full.fj[1] - no_ham.fj[1]];
    let want = hamaker_normal(0.99);
    assert_rel(dot(diff, n), want, 1e-10, "Hamaker contribution in contact");
    assert!(dot(diff, tangent()).abs() <= 1e-12 * want.abs());
    assert_eq!(full.torque, no_ham.torque, "Hamaker adds no torque");
}

#[test]
fn switches_elastic_off() {
    // Overlap with approach, slip and spin; elastic off: no normal force and no viscous
    // partner of it; the Coulomb limit μ f_e is 0, so no tangential force either.
    let c = coeffs(false, true, true, false, false);
    let o = eval(&c, &busy_scene(0.99));
    assert_eq!(o.fj.map(f64::abs), [0.0; 2]);
    assert_eq!(o.torque.map(f64::abs), [0.0; 2]);
}

#[test]
fn switches_viscous_off() {
    // Approaching pair: without viscosity the force is f_e exactly, whatever the speed.
    let c = coeffs(true, false, false, false, false);
    let moving = eval(&c, &busy_scene(0.99));
    let still = eval(&c, &Scene::at(0.99));
    assert_eq!(moving.fj, still.fj);
    // With it the difference is A f_e' ḣ (ḣ = 2e-3); rel 1e-8 (the difference is 4e-5 of f).
    let cv = coeffs(true, true, false, false, false);
    let v = eval(&cv, &busy_scene(0.99));
    let h = 1.0 - 0.99;
    assert_rel(
        v.normal() - still.normal(),
        a_visc() * f_e_prime(h, 1.5) * 2e-3,
        1e-8,
        "f_vn",
    );
}

#[test]
fn switches_friction_off() {
    // Slip and spin in contact, friction off (bonds off): no tangential force, no torque,
    // no ξ history.
    let c = coeffs(true, true, false, true, false);
    let mut pairs = one_pair(0.0, 0, 0.0);
    let o = eval_with(&c, 0.0, &busy_scene(0.99), &mut pairs);
    assert!(o.f_t().abs() <= 1e-15 * o.normal().abs());
    assert_eq!((o.torque, pairs.tangential[0]), ([0.0; 2], 0.0));
}

#[test]
fn switches_bonds_off() {
    // A pair marked bonded, stretched by 1e-3 with a relative rotation: bonds off (and
    // Hamaker off) means no tension and no flexure torque.
    let c = coeffs(true, true, true, false, false);
    let mut pairs = one_pair(0.0, 1, 0.005);
    let o = eval_with(&c, 0.0, &busy_scene(1.001), &mut pairs);
    assert_eq!((o.fj, o.torque), ([0.0; 2], [0.0; 2]));
    // In contact, spinning: the torques are the tangential ones only (+f_t/2 on both).
    let mut pairs = one_pair(0.0, 1, 0.005);
    let o = eval_with(&c, 0.0, &busy_scene(0.99), &mut pairs);
    assert_eq!(o.torque[0], o.torque[1], "no antisymmetric flexure torque");
    assert_eq!(o.stats.bonds, 0);
}

// ---------------------------------------------------------------------------------------------
// History at the start of a scene.
// ---------------------------------------------------------------------------------------------

#[test]
fn tangential_history_starts_at_zero() {
    // ξ is the tangential displacement accumulated since the contact formed (MODEL.md §2.3).
    // A scene built from a structure at time 0 has accumulated nothing yet; after one step
    // of length dt it holds ξ̇ dt (to first order). Two touching particles sliding past each
    // other at relative tangential speed w = 1e-3; friction only (elastic on to set μ f_e).
    let mut params = JobParams::study(1e-6, 1);
    params.model = model(true, false, true, false, false);
    params.particles = 2;
    params.protocol.pre_relax_ns = 1e6;
    params.protocol.sampling.pre_relax_interval_ns = 1e4;
    // Validation needs a target density above the structure's and a final cell side above
    // twice the list range (2 · 1.2 d): 0.1 gives 3.96 d.
    params.protocol.initial_density = 0.01;
    params.protocol.target_density = 0.1;
    let side = 8.0;
    let w = 1e-3;
    let structure = Structure {
        x: vec![3.0, 3.0],
        y: vec![3.0, 3.99],
        vx: vec![0.0, -w], // t = (−n_y, n_x) = (−1, 0) for n = (0, 1): ξ̇ = w
        vy: vec![0.0, 0.0],
        omega: vec![0.0, 0.0],
        side,
    };
    let sim = Simulation::with_structure(&params, structure).expect("scene");
    let xi0 = sim.state().pairs.tangential[0];
    // Exactly zero at t = 0 (no step has been taken).
    assert_eq!(
        xi0,
        0.0,
        "ξ at t = 0 should be 0, engine has {xi0:e} (= ξ̇·dt = {:e})",
        w * DT
    );
    // After one step: ξ̇ dt. The particles move by 4e-5 d, which changes n and hence ξ̇ by
    // O(1e-5) relative: tolerance 1e-4.
    let mut sim = sim;
    sim.step(&mut Vec::new()).expect("step");
    assert_rel(
        sim.state().pairs.tangential[0],
        w * DT,
        1e-4,
        "ξ after one step",
    );
}
