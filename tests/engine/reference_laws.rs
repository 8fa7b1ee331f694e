//! The pair kernel against its scalar reference, `contact::reference::pair`, pair by pair.
//!
//! Many disjoint random pairs (particles 2k and 2k + 1 for the k-th), aimed at every
//! regime of MODEL.md §2, go into one pair list, in ascending i (the kernel's window path,
//! full chunks of eight and a partial last one) and shuffled (its gathers), with far pairs
//! (attraction only) likewise; for every law set of tests/engine/golden.rs and three kinds of
//! evaluation (a compression step that forms bonds, a step at fixed cell that does not, and
//! the forces of a state with no time passing), on every backend. A disjoint pair's
//! particle forces and torques are that pair's, so each is compared with the reference, and
//! so is the history it writes back; the kernel's totals with the sums of the reference.
//!
//! Tolerance. Positions lie on a grid of 2⁻²⁵ d, so that x_j − x_i + kL and r² are exact in
//! both (|Δx| < 2: 26 significant bits, squares of 52, their sum below 2⁵³ ulps) and r, the
//! overlap h = 1 − r (Sterbenz) and √h agree bit for bit: the overlap's cancellation, which
//! would magnify one ulp of r by 1/h, is not in the comparison. What remains differs by
//! rounding only: the kernel fuses `a b + c` (one rounding for two), forms 1/r and the
//! Hamaker force from one division (1/r = D q, f_a = A_H r q − shift, q = 1/(r D)) and the
//! Coulomb cut-back in closed form (2μK_H/c_m · h(1 + c_H h) for μ f_e/(c_m a)), and
//! compares the neck stress with σ_b multiplied through by π a_e³. Each quantity is a chain
//! of at most about twenty such operations, each off by at most an ulp (2.2e-16) of the
//! terms it combines, so the two agree to ~20 × 2.2e-16 ≈ 5e-15 of the magnitude of those
//! terms, the pair's *scale* (below; the rates ḣ and ξ̇ and the force itself are sums that
//! may cancel, so the scale is the sum of the magnitudes of their terms, not the result).
//! The tolerance is 1e-12 of the scale: 200 times that bound (the largest differences
//! seen are 1.4e-15, in the dashpots' total), and far below anything a wrong law, sign,
//! mask or history update would give: the smallest law terms here (the dashpots of slowly
//! turning bonds) are ~1e-5 of their scale, and the kernel held to the reference of any
//! other law set fails by 7e-2 of the scale or more (the last test). The bond state, the
//! counts and the largest overlap must agree exactly; θ_r, computed by the same
//! operations in both, agrees bit for bit.
//! The regimes are aimed far from every threshold (a factor 1.5 from the Coulomb limit and
//! from σ_b, 0.003 d from contact), so that rounding cannot flip a decision.

use crate::common;
use crate::common::LAW_SETS;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use sweep::engine::contact::bond::state;
use sweep::engine::contact::hamaker::sphere_force;
use sweep::engine::contact::reference::{self, Body, History, Pair, PairForces};
use sweep::engine::contact::Coefficients;
use sweep::engine::forces::{compute_on, Kinematics, Loads, PairStats, PairStep};
use sweep::engine::lanes::Backend;
use sweep::engine::neighbor::{FarPairs, PairList};
use sweep::engine::params::{JobParams, ModelParams};

/// The tolerance, relative to a pair's scale (see the head of the file).
const REL: f64 = 1e-12;
/// Cell side (units of d).
const SIDE: f64 = 24.0;
/// Positions are multiples of this (2⁻²⁵ d).
const GRID: f64 = 1.0 / (1u64 << 25) as f64;
/// Near pairs (the aims in turn) and far pairs, neither a multiple of 8.
const NEAR_PAIRS: usize = 1525;
const FAR_PAIRS: usize = 301;

/// The regimes the generator aims at (the reference's flags confirm them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Aim {
    /// Apart beyond every law's range.
    Beyond,
    /// Apart within the Hamaker range, beyond d + δ₀.
    Attraction,
    /// Apart within δ₀ of contact: the capped attraction.
    Capped,
    /// Touching at small overlaps (about h_eq), fast.
    TouchSmall,
    /// Touching at large overlaps, fast.
    TouchLarge,
    /// Touching with a tangential spring well below μ f_e.
    Stick,
    /// Touching with a spring well beyond μ f_e.
    Slide,
    /// Bonded, touching, well below σ_b.
    BondTouching,
    /// Bonded, stretched, well below σ_b.
    BondStretched,
    /// Bonded and breaking by tension, by flexure, by shear.
    BreakTension,
    BreakFlexure,
    BreakShear,
    /// Free and touching: bonds where the step forms bonds.
    Form,
    /// Free and touching with a spring beyond the neck's shear strength: bonds and
    /// breaks in the same evaluation.
    FormBreaking,
    /// Stored broken, touching (stays broken) or apart (is free again).
    BrokenTouching,
    BrokenApart,
}

const AIMS: [Aim; 16] = [
    Aim::Beyond,
    Aim::Attraction,
    Aim::Capped,
    Aim::TouchSmall,
    Aim::TouchLarge,
    Aim::Stick,
    Aim::Slide,
    Aim::BondTouching,
    Aim::BondStretched,
    Aim::BreakTension,
    Aim::BreakFlexure,
    Aim::BreakShear,
    Aim::Form,
    Aim::FormBreaking,
    Aim::BrokenTouching,
    Aim::BrokenApart,
];

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
}

fn sign(rng: &mut ChaCha8Rng) -> f64 {
    if rng.next_u64() & 1 == 0 {
        1.0
    } else {
        -1.0
    }
}

fn on_grid(v: f64) -> f64 {
    (v / GRID).round() * GRID
}

/// The laws' thresholds at the default model, to aim the regimes.
struct Thresholds {
    c: Coefficients,
    dt: f64,
}

impl Thresholds {
    /// μ f_e / (c_m a): the spring displacement at the Coulomb limit.
    fn coulomb_xi(&self, h: f64) -> f64 {
        let c = &self.c;
        c.mindlin.mu * c.hertz.force(h, h.sqrt()) / c.mindlin.stiffness(0.5 * h.sqrt())
    }
    /// a_e at overlap h (h < 0: apart).
    fn a_e(&self, h: f64) -> f64 {
        self.c.bond.effective_radius(0.5 * h.max(0.0).sqrt())
    }
    /// ξ at which the neck shear 2|f_t|/(π a_e²) reaches σ_b (k_t = c_m a_e).
    fn shear_xi(&self, h: f64) -> f64 {
        let a_e = self.a_e(h);
        self.c.bond.strength * std::f64::consts::PI * a_e * a_e
            / (2.0 * self.c.mindlin.stiffness(a_e))
    }
    /// θ_r at which the neck bending 4|M|/(π a_e³) reaches σ_b.
    fn flexure_theta(&self, h: f64) -> f64 {
        let a_e = self.a_e(h);
        self.c.bond.strength * std::f64::consts::PI * a_e.powi(3)
            / (4.0 * self.c.bond.flexure_stiffness(a_e))
    }
}

/// What the generator decides for one pair: centre distance, history, speed scale.
struct Plan {
    r: f64,
    history: History,
    speed: f64,
}

fn plan(rng: &mut ChaCha8Rng, t: &Thresholds, aim: Aim) -> Plan {
    let s_b = t.c.bond.breaking_stretch();
    let junk = |rng: &mut ChaCha8Rng| History {
        tangential: uniform(rng, -1e-3, 1e-3),
        bond: [state::FREE, state::BONDED, state::BROKEN][(rng.next_u64() % 3) as usize],
        rotation: uniform(rng, -0.01, 0.01),
    };
    let bonded = |rng: &mut ChaCha8Rng, h: f64, xi: f64, theta: f64| History {
        tangential: sign(rng) * xi * t.shear_xi(h),
        bond: state::BONDED,
        rotation: sign(rng) * theta * t.flexure_theta(h),
    };
    let free = History::default();
    let touching = |rng: &mut ChaCha8Rng| 1.0 - uniform(rng, 1e-4, 0.02);
    let (r, history, speed) = match aim {
        Aim::Beyond => (uniform(rng, 1.55, 1.9), junk(rng), 1e-2),
        // (A bond stored this far apart would break: that is BreakTension's.)
        Aim::Attraction => {
            let bond = [state::FREE, state::BROKEN][(rng.next_u64() % 2) as usize];
            (uniform(rng, 1.06, 1.45), with_bond(junk(rng), bond), 1e-2)
        }
        Aim::Capped => (uniform(rng, 1.003, 1.035), free, 1e-2),
        Aim::TouchSmall => (1.0 - uniform(rng, 2e-4, 2e-3), free, 1e-2),
        Aim::TouchLarge => (1.0 - uniform(rng, 0.01, 0.08), free, 1e-2),
        Aim::Stick | Aim::Slide => {
            let h = uniform(rng, 5e-4, 0.05);
            let factor = if aim == Aim::Stick {
                uniform(rng, 0.05, 0.6)
            } else {
                uniform(rng, 1.5, 4.0)
            };
            let cut = t.coulomb_xi(h);
            let history = History {
                tangential: sign(rng) * factor * cut,
                ..free
            };
            // |ξ̇| dt ≤ 0.08 of the limit's ξ: the aim holds after the step.
            (1.0 - h, history, 0.02 * cut / t.dt)
        }
        Aim::BondTouching => {
            let (r, xi, theta) = (
                touching(rng),
                uniform(rng, 0.0, 0.3),
                uniform(rng, 0.0, 0.3),
            );
            (r, bonded(rng, 1.0 - r, xi, theta), 1e-4)
        }
        Aim::BondStretched => {
            let (r, theta) = (1.0 + uniform(rng, 0.05, 0.5) * s_b, uniform(rng, 0.0, 0.2));
            (r, bonded(rng, 1.0 - r, 0.2, theta), 1e-4)
        }
        Aim::BreakTension => {
            let r = 1.0 + uniform(rng, 1.5, 3.0) * s_b;
            (r, bonded(rng, 1.0 - r, 0.2, 0.2), 1e-4)
        }
        Aim::BreakFlexure => {
            let r = if rng.next_u64() & 1 == 0 {
                touching(rng)
            } else {
                1.0 + uniform(rng, 0.05, 0.3) * s_b
            };
            let theta = uniform(rng, 1.5, 3.0);
            (r, bonded(rng, 1.0 - r, 0.2, theta), 1e-4)
        }
        Aim::BreakShear => {
            let (r, xi) = (touching(rng), uniform(rng, 1.5, 3.0));
            (r, bonded(rng, 1.0 - r, xi, 0.2), 1e-4)
        }
        // A spring of at most 0.3 of the neck's shear strength: the new bond holds.
        Aim::Form => {
            let (r, xi) = (touching(rng), sign(rng) * uniform(rng, 0.0, 0.3));
            let history = History {
                tangential: xi * t.shear_xi(1.0 - r),
                ..with_bond(junk(rng), state::FREE)
            };
            (r, history, 1e-3)
        }
        Aim::FormBreaking => {
            let (r, xi) = (touching(rng), sign(rng) * uniform(rng, 1.5, 3.0));
            let history = History {
                tangential: xi * t.shear_xi(1.0 - r),
                ..with_bond(junk(rng), state::FREE)
            };
            (r, history, 1e-3)
        }
        Aim::BrokenTouching => (touching(rng), with_bond(junk(rng), state::BROKEN), 1e-3),
        Aim::BrokenApart => {
            let r = uniform(rng, 1.003, 1.2);
            (r, with_bond(junk(rng), state::BROKEN), 1e-3)
        }
    };
    Plan { r, history, speed }
}

fn with_bond(history: History, bond: u8) -> History {
    History { bond, ..history }
}

/// A pair at centre distance about `r` in a random direction, on the grid; across the
/// periodic boundary (in x, y or both) for about a third of the pairs.
fn place(rng: &mut ChaCha8Rng, r: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let angle = uniform(rng, 0.0, std::f64::consts::TAU);
    let d = [on_grid(r * angle.cos()), on_grid(r * angle.sin())];
    let periodic = rng.next_u64().is_multiple_of(3);
    let mut xi = [0.0; 2];
    let mut xj = [0.0; 2];
    let mut image = [0.0; 2];
    for a in 0..2 {
        xi[a] = if periodic && d[a].abs() > 0.2 {
            // Within |d| of the edge it crosses.
            let f = uniform(rng, 0.05, 0.95) * d[a].abs();
            on_grid(if d[a] > 0.0 { SIDE - f } else { f })
        } else {
            on_grid(uniform(rng, 2.0, SIDE - 2.0))
        };
        xj[a] = xi[a] + d[a];
        if xj[a] >= SIDE {
            (xj[a], image[a]) = (xj[a] - SIDE, 1.0);
        } else if xj[a] < 0.0 {
            (xj[a], image[a]) = (xj[a] + SIDE, -1.0);
        }
    }
    (xi, xj, image)
}

fn body(rng: &mut ChaCha8Rng, x: [f64; 2], speed: f64) -> Body {
    Body {
        x: x[0],
        y: x[1],
        vx: uniform(rng, -speed, speed),
        vy: uniform(rng, -speed, speed),
        omega: uniform(rng, -speed, speed),
    }
}

/// The random pairs, each with the regime it was aimed at, and the far pairs.
fn pairs(seed: u64) -> (Vec<(Aim, Pair)>, Vec<Pair>) {
    let t = Thresholds {
        c: coefficients("all laws"),
        dt: 0.04,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut near = Vec::new();
    for q in 0..NEAR_PAIRS {
        let aim = AIMS[q % AIMS.len()];
        let p = plan(&mut rng, &t, aim);
        let (xi, xj, image) = place(&mut rng, p.r);
        let (i, j) = (body(&mut rng, xi, p.speed), body(&mut rng, xj, p.speed));
        let history = p.history;
        near.push((
            aim,
            Pair {
                i,
                j,
                image,
                history,
            },
        ));
    }
    let far = (0..FAR_PAIRS)
        .map(|_| {
            let r = uniform(&mut rng, 1.003, 1.9);
            let (xi, xj, image) = place(&mut rng, r);
            let (i, j) = (body(&mut rng, xi, 1e-2), body(&mut rng, xj, 1e-2));
            Pair {
                i,
                j,
                image,
                history: History::default(),
            }
        })
        .collect();
    (near, far)
}

fn model(set: &str) -> ModelParams {
    let mut m = JobParams::study(1e-6, 1).model;
    common::apply_law_set(&mut m, set);
    m
}

fn coefficients(set: &str) -> Coefficients {
    Coefficients::new(&model(set))
}

/// The kinds of evaluation: (name, history dt, strain rate, bonds form).
const STEPS: [(&str, f64, f64, bool); 3] = [
    ("compression step", 0.04, 2.5e-3, true),
    ("fixed-cell step", 0.04, 0.0, false),
    ("forces of a state", 0.0, 0.0, false),
];

/// The magnitudes of the terms each result of a pair is a sum of (the tolerance's scale).
#[derive(Clone, Copy, Default)]
struct Scale {
    force: f64,
    torque: f64,
    xi: f64,
    theta: f64,
    viscous: f64,
    slip: f64,
    breakage: f64,
}

fn scale(c: &Coefficients, step: &PairStep, p: &Pair, out: &PairForces) -> Scale {
    let (l, reg, dt) = (c.laws, out.regime, step.history_dt);
    let h = out.overlap;
    let r = 1.0 - h;
    let dv = (p.j.vx - p.i.vx).hypot(p.j.vy - p.i.vy);
    // The magnitudes of the terms of ḣ, ξ̇ and θ̇_r.
    let rate_h = step.strain_rate.abs() * r + dv;
    let rate_xi = dv + 0.5 * (p.i.omega.abs() + p.j.omega.abs());
    let rate_theta = p.i.omega.abs() + p.j.omega.abs();
    let visc = if l.viscous { c.viscous.time } else { 0.0 };
    let mut s = Scale::default();
    let mut damping = 0.0; // Σ A k rate² over the dashpots
    if l.elastic && reg.touching {
        let k = c.hertz.stiffness_at(h, h.sqrt());
        s.force += c.hertz.force(h, h.sqrt()) + visc * k * rate_h;
        damping += visc * k * rate_h * rate_h;
    }
    let k_b = c.bond.tension_stiffness;
    if reg.bonded {
        s.force += k_b * (h.abs() + visc * rate_h);
        damping += visc * k_b * rate_h * rate_h;
    }
    if l.hamaker && reg.in_range {
        let hm = &c.hamaker;
        s.force += sphere_force(hm.constant, r.max(hm.min_distance)) + hm.shift;
    }
    let a = 0.5 * h.max(0.0).sqrt();
    let a_e = if reg.bonded {
        c.bond.effective_radius(a)
    } else {
        a
    };
    s.xi = p.history.tangential.abs() + rate_xi * dt + out.history.tangential.abs();
    if l.friction && reg.contact {
        let k_t = c.mindlin.stiffness(a_e);
        let f_t = k_t * (s.xi + visc * rate_xi);
        s.force += f_t;
        s.torque += 0.5 * f_t;
        damping += visc * k_t * rate_xi * rate_xi;
        if reg.sliding && l.elastic {
            s.slip = c.mindlin.mu * c.hertz.force(h, h.sqrt()) * s.xi;
        }
    }
    s.theta = p.history.rotation.abs() + rate_theta * dt;
    if reg.bonded {
        let k_r = c.bond.flexure_stiffness(a_e);
        s.torque += k_r * (s.theta + visc * rate_theta);
        damping += visc * k_r * rate_theta * rate_theta;
        if reg.broke {
            let share = if l.friction {
                c.mindlin.stiffness(a_e - a)
            } else {
                0.0
            };
            s.breakage = 0.5 * (k_b * h * h + k_r * s.theta * s.theta + share * s.xi * s.xi);
        }
    }
    s.viscous = damping * dt;
    s
}

/// The largest |kernel − reference| / scale seen per quantity, and what failed.
#[derive(Default)]
struct Worst {
    force: f64,
    torque: f64,
    xi: f64,
    theta: f64,
    viscous: f64,
    slip: f64,
    breakage: f64,
    virial: f64,
    failures: Vec<String>,
}

impl Worst {
    fn check(
        &mut self,
        what: &str,
        got: f64,
        want: f64,
        scale: f64,
        worst: fn(&mut Worst) -> &mut f64,
    ) {
        let diff = (got - want).abs();
        let rel = if diff == 0.0 { 0.0 } else { diff / scale };
        let w = worst(self);
        *w = w.max(rel);
        if (rel > REL || rel.is_nan()) && self.failures.len() < 40 {
            self.failures.push(format!(
                "{what}: kernel {got:e}, reference {want:e}, |diff| {diff:e} = {rel:e} of the scale {scale:e}"
            ));
        }
    }

    fn exact<T: PartialEq + std::fmt::Debug>(&mut self, what: &str, got: T, want: T) {
        if got != want && self.failures.len() < 40 {
            self.failures
                .push(format!("{what}: kernel {got:?}, reference {want:?}"));
        }
    }
}

/// The kernel's results for the pairs: forces, torques, the list after, the totals.
struct Kernel {
    fx: Vec<f64>,
    fy: Vec<f64>,
    torque: Vec<f64>,
    list: PairList,
    stats: PairStats,
}

/// One kernel call on the pairs, the near list in the order `order` (list position →
/// pair), the far list in `far_order`; pair k's particles are 2k and 2k + 1 (the far
/// pairs' follow the near ones').
fn run(
    backend: Backend,
    c: &Coefficients,
    step: &PairStep,
    (near, far): (&[Pair], &[Pair]),
    (order, far_order): (&[usize], &[usize]),
) -> Kernel {
    let bodies: Vec<Body> = near.iter().chain(far).flat_map(|p| [p.i, p.j]).collect();
    let field = |f: fn(&Body) -> f64| bodies.iter().map(f).collect::<Vec<f64>>();
    let (x, y, vx, vy, omega) = (
        field(|b| b.x),
        field(|b| b.y),
        field(|b| b.vx),
        field(|b| b.vy),
        field(|b| b.omega),
    );
    let base = 2 * near.len() as u32;
    let mut list = PairList {
        i: order.iter().map(|&k| 2 * k as u32).collect(),
        j: order.iter().map(|&k| 2 * k as u32 + 1).collect(),
        image_x: order.iter().map(|&k| near[k].image[0]).collect(),
        image_y: order.iter().map(|&k| near[k].image[1]).collect(),
        tangential: order.iter().map(|&k| near[k].history.tangential).collect(),
        bond: order.iter().map(|&k| near[k].history.bond).collect(),
        rotation: order.iter().map(|&k| near[k].history.rotation).collect(),
        far: FarPairs {
            i: far_order.iter().map(|&k| base + 2 * k as u32).collect(),
            j: far_order.iter().map(|&k| base + 2 * k as u32 + 1).collect(),
            image_x: far_order.iter().map(|&k| far[k].image[0]).collect(),
            image_y: far_order.iter().map(|&k| far[k].image[1]).collect(),
        },
    };
    let n = bodies.len();
    // Poisoned: compute must overwrite every particle's loads.
    let (mut fx, mut fy, mut torque) = (vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n]);
    let stats = compute_on(
        backend,
        c,
        step,
        &Kinematics {
            x: &x,
            y: &y,
            vx: &vx,
            vy: &vy,
            omega: &omega,
        },
        &mut list,
        &mut Loads {
            fx: &mut fx,
            fy: &mut fy,
            torque: &mut torque,
            sums: &mut Default::default(),
        },
    );
    Kernel {
        fx,
        fy,
        torque,
        list,
        stats,
    }
}

/// Compare one kernel call with the reference, pair by pair and in its totals.
#[allow(clippy::too_many_arguments)]
fn compare(
    case: &str,
    c: &Coefficients,
    step: &PairStep,
    (near, far): (&[Pair], &[Pair]),
    (order, far_order): (&[usize], &[usize]),
    aims: &[Aim],
    k: &Kernel,
    worst: &mut Worst,
) {
    let (mut contacts, mut bonds, mut sliding, mut max_overlap) = (0u32, 0u32, 0u32, 0.0f64);
    let mut taken = [0.0f64; 3];
    let mut taken_scale = [0.0f64; 3];
    let (mut virial, mut virial_scale) = ([0.0f64; 4], 0.0f64);
    let base = 2 * near.len();
    let near_pairs = order
        .iter()
        .enumerate()
        .map(|(pos, &q)| (Some(pos), 2 * q, &near[q]));
    let far_pairs = far_order.iter().map(|&q| (None, base + 2 * q, &far[q]));
    for (pos, a, p) in near_pairs.chain(far_pairs) {
        let b = a + 1;
        let want = reference::pair(c, step, p);
        let s = scale(c, step, p, &want);
        let what = |q: &str| match pos {
            Some(pos) => format!("{case}, pair {} ({:?}) at {pos}: {q}", a / 2, aims[a / 2]),
            None => format!("{case}, far pair {}: {q}", (a - base) / 2),
        };
        let [fx, fy] = want.force_on_j;
        worst.check(&what("f_x on j"), k.fx[b], fx, s.force, |w| &mut w.force);
        worst.check(&what("f_y on j"), k.fy[b], fy, s.force, |w| &mut w.force);
        worst.check(&what("f_x on i"), k.fx[a], -fx, s.force, |w| &mut w.force);
        worst.check(&what("f_y on i"), k.fy[a], -fy, s.force, |w| &mut w.force);
        worst.check(
            &what("torque on i"),
            k.torque[a],
            want.torque_i,
            s.torque,
            |w| &mut w.torque,
        );
        worst.check(
            &what("torque on j"),
            k.torque[b],
            want.torque_j,
            s.torque,
            |w| &mut w.torque,
        );
        for (sum, v) in virial.iter_mut().zip(want.virial) {
            *sum += v;
        }
        virial_scale += s.force * (1.0 - want.overlap);
        let Some(pos) = pos else {
            continue; // a far pair has no history, no counts and takes nothing
        };
        let h = &want.history;
        let list = &k.list;
        worst.check(
            &what("ξ after"),
            list.tangential[pos],
            h.tangential,
            s.xi,
            |w| &mut w.xi,
        );
        worst.check(
            &what("θ_r after"),
            list.rotation[pos],
            h.rotation,
            s.theta,
            |w| &mut w.theta,
        );
        worst.exact(&what("bond state after"), list.bond[pos], h.bond);
        contacts += want.regime.contact as u32;
        bonds += want.holds_bond() as u32;
        sliding += want.regime.sliding as u32;
        if want.regime.touching {
            max_overlap = max_overlap.max(want.overlap);
        }
        let t = &want.taken;
        for (q, (v, sc)) in [
            (t.viscous, s.viscous),
            (t.slip, s.slip),
            (t.breakage, s.breakage),
        ]
        .into_iter()
        .enumerate()
        {
            taken[q] += v;
            taken_scale[q] += sc;
        }
    }
    let st = &k.stats;
    let what = |q: &str| format!("{case}: {q}");
    worst.exact(&what("contacts"), st.contacts, contacts);
    worst.exact(&what("bonds"), st.bonds, bonds);
    worst.exact(&what("sliding"), st.sliding, sliding);
    worst.exact(&what("largest overlap"), st.max_overlap, max_overlap);
    let d = &st.dissipation;
    worst.check(&what("viscous"), d.viscous, taken[0], taken_scale[0], |w| {
        &mut w.viscous
    });
    worst.check(&what("slip"), d.slip, taken[1], taken_scale[1], |w| {
        &mut w.slip
    });
    worst.check(
        &what("breakage"),
        d.breakage,
        taken[2],
        taken_scale[2],
        |w| &mut w.breakage,
    );
    for (m, (&got, want)) in st.virial.iter().zip(virial).enumerate() {
        worst.check(
            &what(&format!("virial[{m}]")),
            got,
            want,
            virial_scale,
            |w| &mut w.virial,
        );
    }
}

/// A seeded permutation of 0..n (Fisher–Yates).
fn shuffled(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut v: Vec<usize> = (0..n).collect();
    for k in (1..n).rev() {
        v.swap(k, (rng.next_u64() % (k as u64 + 1)) as usize);
    }
    v
}

fn pair_step((_, history_dt, strain_rate, bonds_form): (&str, f64, f64, bool)) -> PairStep {
    PairStep {
        history_dt,
        strain_rate,
        side: SIDE,
        bonds_form,
    }
}

#[test]
fn the_kernel_computes_what_the_reference_computes_pair_by_pair() {
    common::every_backend_of_this_cpu("reference laws");
    let (near, far) = pairs(18);
    let (aims, near): (Vec<Aim>, Vec<Pair>) = near.into_iter().unzip();
    let ascending: (Vec<usize>, Vec<usize>) = ((0..near.len()).collect(), (0..far.len()).collect());
    let mixed = (shuffled(near.len(), 1), shuffled(far.len(), 2));
    let mut worst = Worst::default();
    let mut calls = 0;
    for set in LAW_SETS {
        let c = coefficients(set);
        for kind in STEPS {
            let step = pair_step(kind);
            for (order_name, order) in [("ascending i", &ascending), ("shuffled", &mixed)] {
                for backend in Backend::available() {
                    let orders = (order.0.as_slice(), order.1.as_slice());
                    let k = run(backend, &c, &step, (&near, &far), orders);
                    let case = format!("{set}, {}, {order_name}, {backend:?}", kind.0);
                    compare(
                        &case,
                        &c,
                        &step,
                        (&near, &far),
                        orders,
                        &aims,
                        &k,
                        &mut worst,
                    );
                    calls += 1;
                }
            }
        }
    }
    println!(
        "{calls} kernel calls of {} near and {} far pairs; largest |kernel − reference| / scale:\n\
         force {:e}, torque {:e}, ξ {:e}, θ_r {:e}; totals: viscous {:e}, slip {:e}, \
         breakage {:e}, virial {:e}",
        near.len(),
        far.len(),
        worst.force,
        worst.torque,
        worst.xi,
        worst.theta,
        worst.viscous,
        worst.slip,
        worst.breakage,
        worst.virial
    );
    assert!(
        worst.failures.is_empty(),
        "kernel and reference differ (tolerance {REL:e} of the scale):\n{}",
        worst.failures.join("\n")
    );
}

#[test]
fn the_random_pairs_are_in_the_regimes_they_aim_at() {
    let (near, far) = pairs(18);
    let c = coefficients("all laws");
    let forming = pair_step(STEPS[0]);
    let fixed = pair_step(STEPS[1]);
    let delta0 = c.hamaker.min_distance - 1.0;
    let mut misses = Vec::new();
    for (k, (aim, p)) in near.iter().enumerate() {
        // Where bonds form every free touching pair bonds: the contact regimes are seen
        // at fixed cell, where they do not.
        let (f, s) = (
            reference::pair(&c, &forming, p),
            reference::pair(&c, &fixed, p),
        );
        let (h, r) = (s.overlap, s.regime);
        let apart = r.in_range && !r.contact && h < 0.0;
        let held = |o: &PairForces| o.holds_bond() && !o.regime.formed;
        let hit = match aim {
            Aim::Beyond => !r.in_range,
            Aim::Attraction => apart && h < -delta0,
            Aim::Capped => apart && h > -delta0,
            Aim::TouchSmall => r.touching && !r.bonded && h < 2e-3,
            Aim::TouchLarge => r.touching && !r.bonded && h > 0.01,
            Aim::Stick => r.touching && !r.bonded && !r.sliding,
            Aim::Slide => r.touching && r.sliding && s.taken.slip > 0.0,
            Aim::BondTouching => r.touching && held(&s) && held(&f),
            Aim::BondStretched => h < 0.0 && held(&s) && held(&f),
            Aim::BreakTension => h < 0.0 && s.regime.broke && f.regime.broke,
            Aim::BreakFlexure | Aim::BreakShear => {
                s.regime.broke && f.regime.broke && s.taken.breakage > 0.0
            }
            Aim::Form => r.touching && !r.bonded && f.regime.formed && f.holds_bond(),
            Aim::FormBreaking => {
                r.touching && f.regime.formed && f.regime.broke && f.history.bond == state::BROKEN
            }
            Aim::BrokenTouching => r.touching && s.history.bond == state::BROKEN,
            Aim::BrokenApart => apart && s.history.bond == state::FREE,
        };
        if !hit {
            misses.push(format!(
                "pair {k} aimed at {aim:?}: at fixed cell {s:?}; forming bonds {f:?}"
            ));
        }
    }
    let periodic = near.iter().filter(|(_, p)| p.image != [0.0, 0.0]).count();
    let far_periodic = far.iter().filter(|p| p.image != [0.0, 0.0]).count();
    let far_attracted = far
        .iter()
        .filter(|p| reference::pair(&c, &fixed, p).regime.in_range)
        .count();
    println!(
        "{} near pairs ({} per regime, {periodic} across the boundary), {} far pairs \
         ({far_periodic} across, {far_attracted} within the attraction's range)",
        near.len(),
        near.len() / AIMS.len(),
        far.len()
    );
    assert!(
        misses.is_empty(),
        "{} pairs miss their regime:\n{}",
        misses.len(),
        misses.join("\n")
    );
    assert!(
        periodic > near.len() / 5 && far_periodic > far.len() / 5,
        "across the boundary: {periodic} near, {far_periodic} far pairs"
    );
    assert!(
        far_attracted > far.len() / 4 && far_attracted < far.len(),
        "{far_attracted} far pairs in range"
    );
    // Full chunks of eight and a partial last one in both lists.
    assert!(near.len() % 8 != 0 && far.len() % 8 != 0 && near.len() > 8 * 100);
}

#[test]
fn the_comparison_tells_every_law_set_from_every_law() {
    // The tolerance's power: the kernel with every law, held to the reference of another
    // law set (one law off, or c_H = 0), must fail by far more than the tolerance.
    let (near, far) = pairs(18);
    let near: Vec<Pair> = near.into_iter().map(|(_, p)| p).collect();
    let aims = [Aim::Beyond; NEAR_PAIRS];
    let orders: (Vec<usize>, Vec<usize>) = ((0..near.len()).collect(), (0..far.len()).collect());
    let orders = (orders.0.as_slice(), orders.1.as_slice());
    let step = pair_step(STEPS[0]);
    let k = run(
        Backend::Portable,
        &coefficients("all laws"),
        &step,
        (&near, &far),
        orders,
    );
    for set in &LAW_SETS[1..] {
        let mut worst = Worst::default();
        let c = coefficients(set);
        compare(set, &c, &step, (&near, &far), orders, &aims, &k, &mut worst);
        let per_pair = [worst.force, worst.torque, worst.xi, worst.theta];
        let largest = per_pair.iter().fold(0.0f64, |a, &b| a.max(b));
        println!(
            "every law against the reference of {set}: largest difference {largest:e} of the scale"
        );
        assert!(largest > 1e6 * REL, "{set}: only {largest:e}");
    }
}
