//! One chunk's laws, in the order of `contact/mod.rs`: classification, the
//! relative motion, the normal force, the tangential force, the force on j
//! and the virial, the torques and the bond's moment and breakage.

use super::bond::{self, Bonding};
use super::coefficients::{LaneCoefficients, Totals};
use super::geometry::{indices, ISide, Sources};
use super::normal::normal;
use super::pipeline::{PairOut, Ring};
use super::tangential::{tangential, Tangential};
use crate::engine::lanes::{Lanes, WIDTH};

/// The geometry of a chunk, read back from the ring.
pub(super) struct PairGeometry<L: Lanes> {
    /// Separation x_j − x_i (nearest image), distance, 1/r, unit normal.
    pub dx: L::F,
    pub dy: L::F,
    pub r: L::F,
    pub nx: L::F,
    pub ny: L::F,
    /// Overlap h = 1 − r, and √h where touching.
    pub h: L::F,
    pub sqrt_h: L::F,
    /// Hamaker attraction f_a.
    pub attraction: L::F,
    /// Lanes in range of any law, lanes that overlap.
    pub in_range: L::M,
    pub touching: L::M,
}

impl<L: Lanes> PairGeometry<L> {
    #[inline(always)]
    unsafe fn read(ring: &Ring<L>, slot: usize) -> Self {
        unsafe {
            let dx = L::load(ring.dx.as_ptr().add(slot));
            let dy = L::load(ring.dy.as_ptr().add(slot));
            let inv_r = L::load(ring.inv_r.as_ptr().add(slot));
            PairGeometry {
                dx,
                dy,
                r: L::load(ring.r.as_ptr().add(slot)),
                nx: L::mul(dx, inv_r),
                ny: L::mul(dy, inv_r),
                h: L::load(ring.h.as_ptr().add(slot)),
                sqrt_h: L::load(ring.sqrt_h.as_ptr().add(slot)),
                attraction: L::load(ring.attraction.as_ptr().add(slot)),
                in_range: ring.in_range[slot / WIDTH],
                touching: ring.touching[slot / WIDTH],
            }
        }
    }
}

/// Relative motion of a chunk's pairs: Δv = v_j − v_i and the two spins.
pub(super) struct Motion<L: Lanes> {
    pub dvx: L::F,
    pub dvy: L::F,
    pub omega_i: L::F,
    pub omega_j: L::F,
}

/// Every law of MODEL.md §2 for the pairs `(q0, n)` of the near list (n = 8
/// when `FULL`), branch-free, from their geometry in the ring at `slot`;
/// the pair forces go to `out` (from its start), the history back to the list.
#[inline(always)]
pub(super) unsafe fn laws<
    L: Lanes,
    const E: bool,
    const V: bool,
    const F: bool,
    const H: bool,
    const B: bool,
    const FULL: bool,
>(
    coef: &LaneCoefficients<L>,
    src: &Sources,
    (q0, n): (usize, usize),
    ring: &Ring<L>,
    slot: usize,
    out: &mut PairOut,
    totals: &mut Totals<L>,
) {
    unsafe {
        let (ii, jj) = indices::<L, FULL>(src.i, src.j, q0, n);
        let ii = ISide::<L>::new::<FULL>(src.i, q0, ii, src.near_ascending, src.particles);
        let g = PairGeometry::<L>::read(ring, slot);

        // Classification: touching, bonded (and newly bonded), in contact.
        let bonding = if B {
            bond::classify::<L, FULL>(coef, src, (q0, n), &g)
        } else {
            Bonding::none()
        };
        let contact = if B {
            L::or(g.touching, bonding.bonded)
        } else {
            g.touching
        };
        totals.contacts += L::count(contact);
        totals.max_overlap = L::max(L::keep(g.touching, g.h), totals.max_overlap);

        // Relative velocity and spins (only the laws that use them).
        let motion = if V || F || B {
            let (vxj, vyj) = L::gather_pair(src.packed.add(2), jj);
            let (vxi, vyi) = ii.fetch_pair((src.vx, src.vy), src.packed.add(2));
            let dvx = L::sub(vxj, vxi);
            let dvy = L::sub(vyj, vyi);
            let (omega_i, omega_j) = if F || B {
                (ii.fetch(src.omega), L::gather(src.omega, jj))
            } else {
                (coef.zero, coef.zero)
            };
            Motion {
                dvx,
                dvy,
                omega_i,
                omega_j,
            }
        } else {
            Motion {
                dvx: coef.zero,
                dvy: coef.zero,
                omega_i: coef.zero,
                omega_j: coef.zero,
            }
        };
        // Approach rate ḣ = −Δv·n + ε̇ r (the affine part of the compression included).
        let h_rate = if V {
            L::fms(
                coef.strain_rate,
                g.r,
                L::fma(motion.dvx, g.nx, L::mul(motion.dvy, g.ny)),
            )
        } else {
            coef.zero
        };

        let normal = normal::<L, E, V, H, B>(coef, &g, &bonding, h_rate, totals);

        // Contact radius a = (h d)^½/2 and effective neck radius a_e = max(a, a_b).
        let a = L::mul(coef.half, g.sqrt_h);
        let a_e = if B { L::max(a, coef.neck_radius) } else { a };

        let t = if F {
            tangential::<L, E, V, B, FULL>(
                coef,
                src,
                (q0, n),
                &g,
                (&bonding, contact),
                &motion,
                (normal.elastic, a, a_e),
                totals,
            )
        } else {
            Tangential {
                force: coef.zero,
                displacement: coef.zero,
            }
        };

        // Force on j: f_n n − f_t t (t = (−n_y, n_x)); the opposite on i.
        let (fxj, fyj) = if F {
            (
                L::keep(
                    g.in_range,
                    L::fma(normal.total, g.nx, L::mul(t.force, g.ny)),
                ),
                L::keep(
                    g.in_range,
                    L::fms(normal.total, g.ny, L::mul(t.force, g.nx)),
                ),
            )
        } else {
            (
                L::keep(g.in_range, L::mul(normal.total, g.nx)),
                L::keep(g.in_range, L::mul(normal.total, g.ny)),
            )
        };
        totals.add_virial(fxj, fyj, g.dx, g.dy);

        // Torques d/2 f_t on both; a bond's moment on top (bond.rs).
        let friction_torque = if F {
            L::mul(coef.half, t.force)
        } else {
            coef.zero
        };
        let (ti, tj) = if B {
            bond::flexure_and_breakage::<L, F, V, FULL>(
                coef,
                src,
                (q0, n),
                &g,
                &bonding,
                &motion,
                (normal.tension, a, a_e),
                &t,
                friction_torque,
                totals,
            )
        } else {
            (friction_torque, friction_torque)
        };
        if F || B {
            L::store_records(out.record.as_mut_ptr().cast(), fxj, fyj, tj, L::neg(ti));
        } else {
            L::store_pairs(out.force.as_mut_ptr().cast(), fxj, fyj);
        }
    }
}
