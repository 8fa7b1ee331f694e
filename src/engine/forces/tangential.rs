//! The tangential force of a chunk: linearised Mindlin, k_t = c_m a, with
//! its viscous partner and the Coulomb cut at μ f_e (bonds do not slide).

use super::bond::Bonding;
use super::coefficients::{LaneCoefficients, Totals};
use super::geometry::{load, store, Sources};
use super::laws::{Motion, PairGeometry};
use crate::engine::lanes::Lanes;

/// The tangential force f_t (on j it is −f_t t) and the displacement ξ kept
/// for the next step (0 where the pair is not in contact).
pub(super) struct Tangential<L: Lanes> {
    pub force: L::F,
    pub displacement: L::F,
}

/// The tangential force of the pairs `(q0, n)`, which are in `contact`, given
/// the Hertz force and the radii (`elastic`, a, a_e). ξ advances in the list;
/// the dashpot's power and the slip's energy go to `totals`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn tangential<
    L: Lanes,
    const E: bool,
    const V: bool,
    const B: bool,
    const FULL: bool,
>(
    coef: &LaneCoefficients<L>,
    src: &Sources,
    (q0, n): (usize, usize),
    g: &PairGeometry<L>,
    (bonding, contact): (&Bonding<L>, L::M),
    motion: &Motion<L>,
    (elastic_normal, a, a_e): (L::F, L::F, L::F),
    totals: &mut Totals<L>,
) -> Tangential<L> {
    unsafe {
        // ξ̇ = Δv·t − (d/2)(ω_i + ω_j).
        let xi_rate = L::fma(
            coef.neg_half,
            L::add(motion.omega_i, motion.omega_j),
            L::fms(motion.dvy, g.nx, L::mul(motion.dvx, g.ny)),
        );
        let arm = if B {
            L::select(bonding.bonded, a_e, a)
        } else {
            a
        };
        let stiffness = L::mul(coef.mindlin_c_m, arm);
        let mut limit = L::mul(coef.mu, elastic_normal);
        if B {
            limit = L::select(bonding.bonded, coef.infinity, limit);
        }
        let xi_trial = L::fma(xi_rate, coef.dt, load::<L, FULL>(src.tangential.add(q0), n));
        let spring = L::mul(stiffness, xi_trial);
        let slide = L::gt(L::abs(spring), limit);
        let sliding = L::and(slide, contact);
        totals.sliding += L::count(sliding);
        // Cut back to |c_m a ξ| = μ f_e: ξ = μ f_e/(c_m a), in closed form.
        let cut = if E {
            L::mul(
                L::mul(coef.slip_per_overlap, g.h),
                L::fma(coef.hertz_c_h, g.h, coef.one),
            )
        } else {
            coef.zero
        };
        let stick = if V {
            L::fma(L::mul(stiffness, coef.viscous_time), xi_rate, spring)
        } else {
            spring
        };
        let force = L::keep(
            contact,
            L::select(slide, L::copysign(limit, xi_trial), stick),
        );
        let displacement = L::keep(
            contact,
            L::select(slide, L::copysign(cut, xi_trial), xi_trial),
        );
        store::<L, FULL>(src.tangential.add(q0), displacement, n);

        // What the step took: the limit force over the slip |ξ_trial| − cut
        // where sliding, the dashpot's A k_t ξ̇² where sticking.
        totals.slip = L::add(
            totals.slip,
            L::keep(sliding, L::mul(limit, L::sub(L::abs(xi_trial), cut))),
        );
        if V {
            let dashpot = L::mul(L::mul(stiffness, coef.viscous_time), xi_rate);
            totals.viscous_power = L::add(
                totals.viscous_power,
                L::keep(L::and_not(contact, slide), L::mul(dashpot, xi_rate)),
            );
        }
        Tangential {
            force,
            displacement,
        }
    }
}
