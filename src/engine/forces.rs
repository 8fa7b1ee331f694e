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

/// Pairs per block of the kernel: the per-pair geometry of one block lives in
/// stack arrays (a few kB, in L1), so the kernel allocates nothing.
const BLOCK: usize = 128;

/// Per-pair geometry of the pairs in range of one block, packed densely
/// (entry `d` belongs to pair `pair[d]`), and the classification of the block.
struct Geometry {
    pair: [u32; BLOCK],
    dx: [f64; BLOCK],
    dy: [f64; BLOCK],
    r: [f64; BLOCK],
    inv_r: [f64; BLOCK],
    /// Overlap h = 1 − r.
    h: [f64; BLOCK],
    /// Hamaker attraction f_a(r) (0 beyond its cutoff or when the law is off).
    attraction: [f64; BLOCK],
    /// Dense indices of the pairs that touch or are bonded (full laws).
    contact: [u32; BLOCK],
    /// Dense indices of the pairs in range that neither touch nor are bonded
    /// (attraction only).
    apart: [u32; BLOCK],
    /// Pairs out of range (listed only when bonds are on: their tangential
    /// history is reset in the gather pass itself).
    out: [u32; BLOCK],
}

/// `n` as an index into a block array: n < BLOCK always holds where this is
/// used (n counts a subset of the pairs before the current one of a block),
/// and the mask lets the compiler drop the bounds check.
#[inline(always)]
fn slot(n: usize) -> usize {
    n & (BLOCK - 1)
}

/// The kernel, block by block: (1) gather dx, dy, r² of every pair, packing
/// those in range and listing those out of range; (2) r, 1/r and the
/// attraction of the pairs in range, branch-free so that it vectorises; (3)
/// classify them into "contact" (touching or bonded) and "apart" (attraction
/// only); (4) all laws for the contact
/// pairs; (5) attraction only for the apart pairs, whose tangential history is
/// reset; (6) no force and no history for the pairs out of range.
///
/// The arithmetic of every pair is that of MODEL.md §2 in the order of
/// `contact/mod.rs`; only the order in which pair forces are summed into the
/// particles differs from a single pass over the list (contact pairs of a
/// block first, then the apart pairs).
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
    let fx = &mut loads.fx[..n];
    let fy = &mut loads.fy[..n];
    let torque = &mut loads.torque[..n];
    fx.fill(0.0);
    fy.fill(0.0);
    torque.fill(0.0);

    let (x, y) = (&kin.x[..n], &kin.y[..n]);
    let (vx, vy, omega) = (&kin.vx[..n], &kin.vy[..n], &kin.omega[..n]);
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

    let mut g = Geometry {
        pair: [0; BLOCK],
        dx: [0.0; BLOCK],
        dy: [0.0; BLOCK],
        r: [0.0; BLOCK],
        inv_r: [0.0; BLOCK],
        h: [0.0; BLOCK],
        attraction: [0.0; BLOCK],
        contact: [0; BLOCK],
        apart: [0; BLOCK],
        out: [0; BLOCK],
    };

    let mut base = 0;
    while base < np {
        let m = BLOCK.min(np - base);
        let end = base + m;

        // (1) Geometry of every pair; those in range are packed densely, the
        // others lose their tangential history (and are listed when bonds are
        // on). Branch-free: a branch on the range would be data-dependent;
        // writing both and advancing one counter is not.
        let mut n_in = 0usize;
        let mut n_out = 0usize;
        {
            let (bi, bj) = (&pi[base..end], &pj[base..end]);
            let (bkx, bky) = (&kx[base..end], &ky[base..end]);
            let bxi = &mut xi_hist[base..end];
            for k in 0..m {
                let i = bi[k] as usize;
                let j = bj[k] as usize;
                let dx = x[j] - x[i] + bkx[k] * side;
                let dy = y[j] - y[i] + bky[k] * side;
                let r2 = dx * dx + dy * dy;
                let in_range = r2 < cutoff2;
                let d = slot(n_in);
                g.pair[d] = (base + k) as u32;
                g.dx[d] = dx;
                g.dy[d] = dy;
                n_in += in_range as usize;
                if FRICTION {
                    // Out of range: no tangential history (in place, branch-free).
                    bxi[k] = if in_range { bxi[k] } else { 0.0 };
                }
                if BONDS {
                    g.out[slot(n_out)] = (base + k) as u32;
                    n_out += !in_range as usize;
                }
            }
        }

        // (2) Distances of the pairs in range, branch-free (vectorises).
        {
            let (gdx, gdy) = (&g.dx[..n_in], &g.dy[..n_in]);
            let (gr, ginv, gh) = (&mut g.r[..n_in], &mut g.inv_r[..n_in], &mut g.h[..n_in]);
            let gfa = &mut g.attraction[..n_in];
            for d in 0..n_in {
                // r² as in (1), recomputed rather than stored there.
                let r = (gdx[d] * gdx[d] + gdy[d] * gdy[d]).sqrt();
                gr[d] = r;
                gh[d] = 1.0 - r;
                if HAMAKER {
                    let (fa, inv_r) = ham.force_and_inverse(r);
                    gfa[d] = fa;
                    ginv[d] = inv_r;
                } else {
                    ginv[d] = 1.0 / r;
                }
            }
        }

        // (3) Classify the pairs in range, branch-free: contact (touching or
        // bonded) or apart.
        let mut n_contact = 0usize;
        let mut n_apart = 0usize;
        for d in 0..n_in {
            let h = g.h[d];
            let mut contact = h > 0.0;
            if BONDS {
                let s = bond_hist[g.pair[d] as usize];
                contact |= (s == bond_state::BONDED) | ((s == bond_state::FREE) & (h >= 0.0));
            }
            g.contact[slot(n_contact)] = d as u32;
            n_contact += contact as usize;
            g.apart[slot(n_apart)] = d as u32;
            n_apart += !contact as usize;
        }

        // (4) Pairs that touch or are bonded: every law.
        for &dd in &g.contact[..n_contact] {
            let k = dd as usize;
            let p = g.pair[k] as usize;
            let i = pi[p] as usize;
            let j = pj[p] as usize;
            let (dx, dy) = (g.dx[k], g.dy[k]);
            let r = g.r[k];
            let inv_r = g.inv_r[k];
            let nx = dx * inv_r;
            let ny = dy * inv_r;
            let h = g.h[k];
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
            let sqrt_h = if touching { h.sqrt() } else { 0.0 };
            if touching {
                contacts += 1;
                max_overlap = max_overlap.max(h);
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
            if HAMAKER {
                f_normal -= g.attraction[k];
            }

            // Contact radius a = (h d)^½ / 2 and effective neck radius of a bond.
            let a = 0.5 * sqrt_h;
            let a_bond = if BONDS { bond.effective_radius(a) } else { 0.0 };

            let mut f_tangential = 0.0;
            if FRICTION {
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

        // (5) Pairs in range that neither touch nor are bonded: attraction only
        // (f_n = −f_a, no viscous or tangential part, no torque); no tangential
        // history; a broken bond that has separated may bond again.
        for &dd in &g.apart[..n_apart] {
            let k = dd as usize;
            let p = g.pair[k] as usize;
            if FRICTION {
                xi_hist[p] = 0.0;
            }
            if BONDS {
                let s = bond_hist[p];
                if s == bond_state::BROKEN && g.h[k] < 0.0 {
                    bond_hist[p] = bond_state::FREE;
                }
            }
            if HAMAKER {
                let i = pi[p] as usize;
                let j = pj[p] as usize;
                let (dx, dy) = (g.dx[k], g.dy[k]);
                let inv_r = g.inv_r[k];
                let f_normal = -g.attraction[k];
                let fxj = f_normal * (dx * inv_r);
                let fyj = f_normal * (dy * inv_r);
                fx[j] += fxj;
                fy[j] += fyj;
                fx[i] -= fxj;
                fy[i] -= fyj;
                vxx += fxj * dx;
                vxy += fxj * dy;
                vyx += fyj * dx;
                vyy += fyj * dy;
            }
        }

        // (6) Out of range: no force, no history (a bond cannot survive there,
        // see `Bond::breaking_stretch`); ξ was reset in (1).
        if BONDS {
            for &pp in &g.out[..n_out] {
                let p = pp as usize;
                bond_hist[p] = bond_state::FREE;
                rot_hist[p] = 0.0;
            }
        }

        base = end;
    }
    PairStats {
        virial: [vxx, vxy, vyx, vyy],
        contacts,
        bonds,
        max_overlap,
    }
}
