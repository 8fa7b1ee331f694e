//! The scalar reference of the pair kernel: one pair of the near list, every
//! law of MODEL.md §2 in the kernel's order, in plain arithmetic, from the law
//! structs of this module (reduced units: d = m = E = 1, time T).
//!
//! [`pair`] computes what `forces::compute` computes for one pair: the force
//! and torques, the history it writes back (ξ, bond state, θ_r), what the
//! dissipative laws took, and the pair's share of the kernel's counts and
//! virial. `tests/engine/reference_laws.rs` compares the two pair by pair over
//! random pairs in every regime; they differ only by rounding (the kernel
//! fuses `a b + c` and orders some products differently). A law that the
//! scene switches off is not evaluated, and the history it owns is left as
//! stored, as in the kernel.

use super::bond::state;
use super::mindlin::Tangential;
use super::Coefficients;
use crate::engine::forces::{Dissipation, PairStep};

/// One particle's kinematics: position, (half-step) velocity, spin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Body {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub omega: f64,
}

/// The history a pair carries in the near list (`neighbor::PairList`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct History {
    /// Tangential displacement ξ (units of d).
    pub tangential: f64,
    /// Bond state, [`state`].
    pub bond: u8,
    /// Relative rotation θ_r since the bond formed (rad).
    pub rotation: f64,
}

/// One pair of the near list: particles i and j, the image of j in
/// multiples of the cell side (−1, 0, 1), and the pair's history.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pair {
    pub i: Body,
    pub j: Body,
    pub image: [f64; 2],
    pub history: History,
}

/// Which laws acted on a pair and what happened to its bond.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Regime {
    /// Within the interaction range (any law).
    pub in_range: bool,
    /// Overlapping, h > 0.
    pub touching: bool,
    /// Carrying a contact force: touching or bonded (the kernel's N_c).
    pub contact: bool,
    /// Bonded during this evaluation (stored bonded, or forming now).
    pub bonded: bool,
    /// The bond formed in this evaluation.
    pub formed: bool,
    /// At the Coulomb limit.
    pub sliding: bool,
    /// The bond broke in this evaluation.
    pub broke: bool,
}

/// What the kernel computes for one pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForces {
    /// The force on j; on i it is the opposite.
    pub force_on_j: [f64; 2],
    /// Torques on i and on j.
    pub torque_i: f64,
    pub torque_j: f64,
    /// The history after the evaluation.
    pub history: History,
    /// What the dissipative laws took over `history_dt` (units of E d³).
    pub taken: Dissipation,
    /// Σ F_a r_b of the pair, [xx, xy, yx, yy] (force on j, separation x_j − x_i).
    pub virial: [f64; 4],
    /// The overlap h = 1 − r (negative apart).
    pub overlap: f64,
    pub regime: Regime,
}

impl PairForces {
    /// Whether the pair still holds a bond (the kernel's bond count).
    pub fn holds_bond(&self) -> bool {
        self.regime.bonded && !self.regime.broke
    }
}

/// The geometry of a pair (MODEL.md §2, "Geometry").
struct Geometry {
    separation: [f64; 2],
    r: f64,
    /// Unit normal n from i to j.
    n: [f64; 2],
    h: f64,
    /// √h where touching, else 0.
    sqrt_h: f64,
    in_range: bool,
    touching: bool,
}

impl Geometry {
    fn of(c: &Coefficients, side: f64, p: &Pair) -> Self {
        let dx = (p.j.x - p.i.x) + p.image[0] * side;
        let dy = (p.j.y - p.i.y) + p.image[1] * side;
        let r2 = dx * dx + dy * dy;
        let in_range = r2 < c.cutoff * c.cutoff;
        let r = r2.sqrt();
        let h = 1.0 - r;
        let touching = in_range && h > 0.0;
        Geometry {
            separation: [dx, dy],
            r,
            n: [dx / r, dy / r],
            h,
            sqrt_h: if touching { h.sqrt() } else { 0.0 },
            in_range,
            touching,
        }
    }
}

/// The bond of a pair in this evaluation (MODEL.md §2.5: a free pair bonds
/// when it comes into contact, h ≥ 0, if the formation rule says so now).
fn bonding(c: &Coefficients, step: &PairStep, g: &Geometry, stored: u8) -> (bool, bool) {
    if !c.laws.bonds {
        return (false, false);
    }
    let formed = step.bonds_form && stored == state::FREE && g.in_range && g.h >= 0.0;
    (formed || (stored == state::BONDED && g.in_range), formed)
}

/// The normal force on j along n (positive: repulsive), the Hertz force f_e,
/// the bond tension, and the dashpots' power (MODEL.md §2.1, 2.2, 2.4, 2.5).
struct Normal {
    total: f64,
    elastic: f64,
    tension: f64,
    viscous_power: f64,
}

fn normal(c: &Coefficients, g: &Geometry, bonded: bool, h_rate: f64) -> Normal {
    let l = c.laws;
    let mut n = Normal {
        total: 0.0,
        elastic: 0.0,
        tension: 0.0,
        viscous_power: 0.0,
    };
    if l.elastic && g.touching {
        n.elastic = c.hertz.force(g.h, g.sqrt_h);
        n.total = n.elastic;
        if l.viscous {
            let dashpot = c
                .viscous
                .partner(c.hertz.stiffness_at(g.h, g.sqrt_h), h_rate);
            n.total += dashpot;
            n.viscous_power += dashpot * h_rate;
        }
    }
    if bonded {
        // f = k_b h for h < 0 (a pull), with its partner A k_b ḣ.
        n.tension = c.bond.tension(g.h);
        n.total -= n.tension;
        if l.viscous && g.h < 0.0 {
            let dashpot = c.viscous.partner(c.bond.tension_stiffness, h_rate);
            n.total += dashpot;
            n.viscous_power += dashpot * h_rate;
        }
    }
    if l.hamaker {
        n.total -= c.hamaker.force(g.r);
    }
    n
}

/// The tangential law of a pair in `contact` (MODEL.md §2.3): k_t = c_m a,
/// c_m a_e for a bond, which does not slide. Off, it leaves ξ as stored.
#[allow(clippy::too_many_arguments)]
fn tangential(
    c: &Coefficients,
    step: &PairStep,
    p: &Pair,
    g: &Geometry,
    (contact, bonded): (bool, bool),
    dv: [f64; 2],
    elastic: f64,
    (a, a_e): (f64, f64),
) -> Tangential {
    if !c.laws.friction {
        return Tangential {
            displacement: p.history.tangential,
            ..Tangential::default()
        };
    }
    if !contact {
        return Tangential::default();
    }
    // ξ̇ = Δv·t − (ω_i + ω_j) d/2, t = (−n_y, n_x).
    let xi_rate = (dv[1] * g.n[0] - dv[0] * g.n[1]) - 0.5 * (p.i.omega + p.j.omega);
    let (arm, limit) = if bonded {
        (a_e, f64::INFINITY)
    } else {
        (a, c.mindlin.mu * elastic)
    };
    c.mindlin.evaluate(
        c.mindlin.stiffness(arm),
        p.history.tangential,
        xi_rate,
        step.history_dt,
        c.laws.viscous.then_some(&c.viscous),
        limit,
    )
}

/// A bond's moment, its breakage and the bond's history after the step.
struct Flexure {
    /// The moment on i (on j the opposite); 0 without a bond.
    moment: f64,
    broke: bool,
    /// The energy the bond held when it broke.
    held: f64,
    viscous_power: f64,
    bond: u8,
    rotation: f64,
}

/// The bond's flexure and breakage (MODEL.md §2.5): M = k_r θ_r with its
/// partner A k_r θ̇_r; it breaks when the neck stress of the elastic tension
/// and moment, or of f_t, exceeds σ_b. A bond broken in contact leaves a
/// `BROKEN` frictional contact until the pair separates (h < 0); θ_r of an
/// unbonded pair stays as stored within range (it restarts at 0 when a bond
/// forms) and is cleared beyond.
#[allow(clippy::too_many_arguments)]
fn flexure(
    c: &Coefficients,
    step: &PairStep,
    p: &Pair,
    g: &Geometry,
    (bonded, formed): (bool, bool),
    (a, a_e): (f64, f64),
    tension: f64,
    t: &Tangential,
) -> Flexure {
    let stored = p.history;
    let mut f = Flexure {
        moment: 0.0,
        broke: false,
        held: 0.0,
        viscous_power: 0.0,
        bond: state::FREE,
        rotation: if g.in_range { stored.rotation } else { 0.0 },
    };
    if stored.bond == state::BROKEN && g.in_range && g.h >= 0.0 {
        f.bond = state::BROKEN;
    }
    if !bonded {
        return f;
    }
    let rel_omega = p.j.omega - p.i.omega;
    let theta = if formed { 0.0 } else { stored.rotation } + rel_omega * step.history_dt;
    let k_r = c.bond.flexure_stiffness(a_e);
    let m_elastic = k_r * theta;
    f.moment = m_elastic;
    if c.laws.viscous {
        let dashpot = c.viscous.partner(k_r, rel_omega);
        f.moment += dashpot;
        f.viscous_power = dashpot * rel_omega;
    }
    f.broke = c.bond.neck_stress(tension, m_elastic, t.force, a_e) > c.bond.strength;
    if !f.broke {
        f.bond = state::BONDED;
        f.rotation = theta;
        return f;
    }
    // ½ k_b h² + ½ k_r θ² + ½ c_m (a_e − a) ξ²: the tangential spring's
    // stiffness falls from c_m a_e to c_m a.
    f.rotation = 0.0;
    f.held = 0.5 * tension * -g.h + 0.5 * m_elastic * theta;
    if c.laws.friction {
        f.held += 0.5 * c.mindlin.stiffness(a_e - a) * t.displacement * t.displacement;
    }
    if g.touching {
        f.bond = state::BROKEN;
    }
    f
}

/// Every law of MODEL.md §2 for one pair of the near list, in the kernel's
/// order: geometry, bond classification, relative motion, normal force
/// (Hertz, its partner, bond tension, attraction), tangential force, force
/// on j, torques, the bond's moment and breakage.
pub fn pair(c: &Coefficients, step: &PairStep, p: &Pair) -> PairForces {
    let l = c.laws;
    let g = Geometry::of(c, step.side, p);
    let (bonded, formed) = bonding(c, step, &g, p.history.bond);
    let contact = g.touching || bonded;

    // Δv = v_j − v_i; approach rate ḣ = −Δv·n + ε̇ r (the affine compression's part included).
    let dv = [p.j.vx - p.i.vx, p.j.vy - p.i.vy];
    let h_rate = step.strain_rate * g.r - (dv[0] * g.n[0] + dv[1] * g.n[1]);
    let fn_ = normal(c, &g, bonded, h_rate);

    // Contact radius a = (h d)^½/2, effective neck radius a_e = max(a, a_b).
    let a = 0.5 * g.sqrt_h;
    let a_e = if l.bonds {
        c.bond.effective_radius(a)
    } else {
        a
    };
    let t = tangential(c, step, p, &g, (contact, bonded), dv, fn_.elastic, (a, a_e));

    // Force on j: f_n n − f_t t; nothing beyond the range.
    let force_on_j = if g.in_range {
        [
            fn_.total * g.n[0] + t.force * g.n[1],
            fn_.total * g.n[1] - t.force * g.n[0],
        ]
    } else {
        [0.0, 0.0]
    };
    let [dx, dy] = g.separation;
    let virial = [
        force_on_j[0] * dx,
        force_on_j[0] * dy,
        force_on_j[1] * dx,
        force_on_j[1] * dy,
    ];

    // Torque d/2 f_t on both; a bond's moment +M on i, −M on j.
    let friction_torque = 0.5 * t.force;
    let mut history = History {
        tangential: t.displacement,
        ..p.history
    };
    let mut taken = Dissipation {
        viscous: fn_.viscous_power + t.viscous_power,
        slip: t.slip,
        breakage: 0.0,
    };
    let mut moment = 0.0;
    let mut broke = false;
    if l.bonds {
        let f = flexure(c, step, p, &g, (bonded, formed), (a, a_e), fn_.tension, &t);
        (moment, broke) = (f.moment, f.broke);
        (history.bond, history.rotation) = (f.bond, f.rotation);
        taken.viscous += f.viscous_power;
        taken.breakage = f.held;
    }
    // The dashpots' power times the step (the kernel books it so).
    taken.viscous *= step.history_dt;
    PairForces {
        force_on_j,
        torque_i: friction_torque + moment,
        torque_j: friction_torque - moment,
        history,
        taken,
        virial,
        overlap: g.h,
        regime: Regime {
            in_range: g.in_range,
            touching: g.touching,
            contact,
            bonded,
            formed,
            sliding: t.sliding,
            broke,
        },
    }
}
