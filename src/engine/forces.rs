//! The pair-force kernel: every law of MODEL.md §2 over the Verlet list, the
//! virial stress and the contact statistics of one step.
//!
//! The kernel is generic over five `const bool`s, one per law, and
//! [`compute`] dispatches once per step to the instance for the scene's laws:
//! a law that is off is compiled out, not skipped by a branch per pair.

use super::contact::bond::state as bond_state;
use super::contact::Coefficients;
use super::neighbor::PairList;

/// Read-only per-particle inputs of the kernel.
pub struct Kinematics<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub vx: &'a [f64],
    pub vy: &'a [f64],
    pub omega: &'a [f64],
}

/// Per-particle outputs of the kernel (overwritten, not accumulated).
pub struct Loads<'a> {
    pub fx: &'a mut [f64],
    pub fy: &'a mut [f64],
    pub torque: &'a mut [f64],
}

/// What one evaluation of all pair forces measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairStats {
    /// Σ_pairs F_a r_b over all pairs: [xx, xy, yx, yy] (units of E d³).
    pub virial: [f64; 4],
    /// Pairs that carry a contact force (h > 0 or bonded), N_c.
    pub contacts: u32,
    /// Bonded pairs after this step.
    pub bonds: u32,
    /// Largest overlap h/d (0 when nothing touches).
    pub max_overlap: f64,
}

/// Evaluate all pair forces for the current positions and (half-step) velocities.
///
/// `strain_rate` is the linear rate of the imposed affine compression, −d ln L/dt
/// in 1/T (0 at fixed cell): it enters the normal approach rate ḣ. History
/// (ξ, bond state, θ_r) is advanced by `dt`.
pub fn compute(
    c: &Coefficients,
    dt: f64,
    strain_rate: f64,
    side: f64,
    kin: &Kinematics,
    pairs: &mut PairList,
    loads: &mut Loads,
) -> PairStats {
    let l = c.laws;
    macro_rules! dispatch {
        ($($e:literal $v:literal $f:literal $h:literal $b:literal),* $(,)?) => {
            match (l.elastic, l.viscous, l.friction, l.hamaker, l.bonds) {
                $(($e, $v, $f, $h, $b) => kernel::<$e, $v, $f, $h, $b>(c, dt, strain_rate, side, kin, pairs, loads),)*
            }
        };
    }
    dispatch!(
        false false false false false, false false false false true,
        false false false true false, false false false true true,
        false false true false false, false false true false true,
        false false true true false, false false true true true,
        false true false false false, false true false false true,
        false true false true false, false true false true true,
        false true true false false, false true true false true,
        false true true true false, false true true true true,
        true false false false false, true false false false true,
        true false false true false, true false false true true,
        true false true false false, true false true false true,
        true false true true false, true false true true true,
        true true false false false, true true false false true,
        true true false true false, true true false true true,
        true true true false false, true true true false true,
        true true true true false, true true true true true,
    )
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kernel<
    const ELASTIC: bool,
    const VISCOUS: bool,
    const FRICTION: bool,
    const HAMAKER: bool,
    const BONDS: bool,
>(
    c: &Coefficients,
    dt: f64,
    strain_rate: f64,
    side: f64,
    kin: &Kinematics,
    pairs: &mut PairList,
    loads: &mut Loads,
) -> PairStats {
    let n = kin.x.len();
    let (fx, fy, torque) = (&mut *loads.fx, &mut *loads.fy, &mut *loads.torque);
    fx[..n].fill(0.0);
    fy[..n].fill(0.0);
    torque[..n].fill(0.0);

    let (x, y, vx, vy, omega) = (kin.x, kin.y, kin.vx, kin.vy, kin.omega);
    let hertz = c.hertz;
    let visc = c.viscous.time;
    let mindlin = c.mindlin;
    let ham = c.hamaker;
    let bond = c.bond;
    let cutoff2 = c.cutoff * c.cutoff;

    let mut vxx = 0.0;
    let mut vxy = 0.0;
    let mut vyx = 0.0;
    let mut vyy = 0.0;
    let mut contacts = 0u32;
    let mut bonds = 0u32;
    let mut max_overlap = 0.0f64;

    let np = pairs.len();
    let (pi, pj) = (&pairs.i[..np], &pairs.j[..np]);
    let (kx, ky) = (&pairs.image_x[..np], &pairs.image_y[..np]);
    let xi_hist = &mut pairs.tangential[..np];
    let bond_hist = &mut pairs.bond[..np];
    let rot_hist = &mut pairs.rotation[..np];

    for p in 0..np {
        let i = pi[p] as usize;
        let j = pj[p] as usize;
        let dx = x[j] - x[i] + kx[p] * side;
        let dy = y[j] - y[i] + ky[p] * side;
        let r2 = dx * dx + dy * dy;
        if r2 >= cutoff2 {
            // Out of range: no force, no history (a bond cannot survive here, see
            // `Bond::breaking_stretch`).
            if FRICTION {
                xi_hist[p] = 0.0;
            }
            if BONDS {
                bond_hist[p] = bond_state::FREE;
                rot_hist[p] = 0.0;
            }
            continue;
        }
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let nx = dx * inv_r;
        let ny = dy * inv_r;
        let h = 1.0 - r;
        let touching = h > 0.0;

        let mut bonded = false;
        if BONDS {
            let s = bond_hist[p];
            if s == bond_state::FREE && h >= 0.0 {
                bond_hist[p] = bond_state::BONDED;
                rot_hist[p] = 0.0;
                bonded = true;
            } else if s == bond_state::BONDED {
                bonded = true;
            } else if s == bond_state::BROKEN && h < 0.0 {
                bond_hist[p] = bond_state::FREE;
            }
        }

        let dvx = vx[j] - vx[i];
        let dvy = vy[j] - vy[i];
        // Approach rate ḣ = −Δv·n + ε̇ r (the affine part of the compression included).
        let h_rate = -(dvx * nx + dvy * ny) + strain_rate * r;

        let mut f_normal = 0.0;
        let mut f_elastic = 0.0;
        let mut sqrt_h = 0.0;
        if touching {
            contacts += 1;
            max_overlap = max_overlap.max(h);
            sqrt_h = h.sqrt();
            if ELASTIC {
                f_elastic = hertz.force(h, sqrt_h);
                f_normal = f_elastic;
                if VISCOUS {
                    f_normal += visc * hertz.stiffness_at(h, sqrt_h) * h_rate;
                }
            }
        } else if bonded {
            contacts += 1;
        }
        let mut tension = 0.0;
        if BONDS && bonded && h < 0.0 {
            tension = -bond.tension_stiffness * h;
            f_normal -= tension;
            if VISCOUS {
                f_normal += visc * bond.tension_stiffness * h_rate;
            }
        }
        if HAMAKER && r < ham.cutoff {
            f_normal -= ham.force(r);
        }

        // Contact radius a = (h d)^½ / 2 and effective neck radius of a bond.
        let a = 0.5 * sqrt_h;
        let a_bond = if BONDS { bond.effective_radius(a) } else { 0.0 };

        let mut f_tangential = 0.0;
        if FRICTION {
            if touching || bonded {
                // ξ̇ = Δv·t − (ω_i + ω_j) d/2, t = (−n_y, n_x).
                let xi_rate = -dvx * ny + dvy * nx - 0.5 * (omega[i] + omega[j]);
                let (stiffness, limit) = if bonded {
                    (mindlin.stiffness(a_bond), f64::INFINITY)
                } else {
                    (mindlin.stiffness(a), mindlin.mu * f_elastic)
                };
                let t = mindlin.evaluate(
                    stiffness,
                    xi_hist[p],
                    xi_rate,
                    dt,
                    if VISCOUS { visc } else { 0.0 },
                    limit,
                );
                xi_hist[p] = t.displacement;
                f_tangential = t.force;
            } else {
                xi_hist[p] = 0.0;
            }
        }

        // Force on j: f_n n − f_t t; the opposite on i. Torque d/2 f_t on both.
        let fxj = f_normal * nx + f_tangential * ny;
        let fyj = f_normal * ny - f_tangential * nx;
        fx[j] += fxj;
        fy[j] += fyj;
        fx[i] -= fxj;
        fy[i] -= fyj;
        if FRICTION {
            let tq = 0.5 * f_tangential;
            torque[i] += tq;
            torque[j] += tq;
        }
        vxx += fxj * dx;
        vxy += fxj * dy;
        vyx += fyj * dx;
        vyy += fyj * dy;

        if BONDS && bonded {
            // Flexure: θ_r = ∫(ω_j − ω_i) dt; M = −k_r θ_r on j, +k_r θ_r on i.
            let rel_omega = omega[j] - omega[i];
            let theta = rot_hist[p] + rel_omega * dt;
            rot_hist[p] = theta;
            let k_r = bond.flexure_stiffness(a_bond);
            let mut moment = k_r * theta;
            if VISCOUS {
                moment += visc * k_r * rel_omega;
            }
            torque[j] -= moment;
            torque[i] += moment;
            let stress = bond.neck_stress(tension, k_r * theta, f_tangential, a_bond);
            if stress > bond.strength {
                rot_hist[p] = 0.0;
                bond_hist[p] = if touching {
                    bond_state::BROKEN
                } else {
                    bond_state::FREE
                };
            } else {
                bonds += 1;
            }
        }
    }
    PairStats {
        virial: [vxx, vxy, vyx, vyy],
        contacts,
        bonds,
        max_overlap,
    }
}
