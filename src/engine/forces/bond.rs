//! Bonds in a chunk: which pairs are bonded (and which bond now), the
//! flexural moment M = k_r θ_r with its viscous partner, and breakage when
//! the neck stress exceeds σ_b.

use super::coefficients::{LaneCoefficients, Totals};
use super::geometry::{load, store, Sources};
use super::laws::{Motion, PairGeometry};
use super::tangential::Tangential;
use crate::engine::contact::bond::state;
use crate::engine::lanes::Lanes;

/// The bond masks of a chunk.
pub(super) struct Bonding<L: Lanes> {
    /// Bonded this step (including the newly bonded).
    pub bonded: L::M,
    /// Bonded this step for the first time.
    pub newly: L::M,
    /// Stored as broken (an ordinary contact until it separates).
    pub broken: L::M,
}

impl<L: Lanes> Bonding<L> {
    /// Without the bond law.
    #[inline(always)]
    pub unsafe fn none() -> Self {
        let none = unsafe { L::mask(0) };
        Bonding {
            bonded: none,
            newly: none,
            broken: none,
        }
    }
}

/// Classify the pairs `(q0, n)` by their stored bond state; unbonded pairs
/// that touch bond now if the formation rule says so.
#[inline(always)]
pub(super) unsafe fn classify<L: Lanes, const FULL: bool>(
    coef: &LaneCoefficients<L>,
    src: &Sources,
    (q0, n): (usize, usize),
    g: &PairGeometry<L>,
) -> Bonding<L> {
    unsafe {
        let eq = |v: u8| {
            if FULL {
                L::bytes_eq(src.bond.add(q0), v)
            } else {
                L::bytes_eq_n(src.bond.add(q0), v, n)
            }
        };
        let free = eq(state::FREE);
        let bonded = eq(state::BONDED);
        let broken = eq(state::BROKEN);
        let newly = if coef.bonds_form {
            L::and(L::and(free, L::ge(g.h, coef.zero)), g.in_range)
        } else {
            L::mask(0)
        };
        Bonding {
            bonded: L::or(newly, L::and(bonded, g.in_range)),
            newly,
            broken,
        }
    }
}

/// The torques (on i, on j) of the pairs `(q0, n)`: the friction torque
/// d/2 f_t on both, and a bond's moment, −M on j and +M on i. Advances θ_r
/// and the bond state in the list; a bond breaks when
/// max(T/(π a_e²) + 4|M|/(π a_e³), 2|f_t|/(π a_e²)) > σ_b, and the energy it
/// held (tension, flexure, the tangential spring's share of the neck) goes
/// to `totals.breakage`; the rotational dashpot's power to `totals.viscous_power`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn flexure_and_breakage<
    L: Lanes,
    const F: bool,
    const V: bool,
    const FULL: bool,
>(
    coef: &LaneCoefficients<L>,
    src: &Sources,
    (q0, n): (usize, usize),
    g: &PairGeometry<L>,
    bonding: &Bonding<L>,
    motion: &Motion<L>,
    (tension, a, a_e): (L::F, L::F, L::F),
    t: &Tangential<L>,
    friction_torque: L::F,
    totals: &mut Totals<L>,
) -> (L::F, L::F) {
    unsafe {
        let rotation = src.rotation.add(q0);
        let bond = src.bond.add(q0);
        let theta_stored = load::<L, FULL>(rotation, n);
        if L::none(bonding.bonded) {
            // No bond in the chunk (the rule once a packing's bonds have
            // broken): what the general branch computes with every bond mask
            // clear, without the moment and the breakage test.
            store::<L, FULL>(rotation, L::keep(g.in_range, theta_stored), n);
            let broken_out = L::and(L::and(bonding.broken, g.in_range), L::ge(g.h, coef.zero));
            L::store_bytes_n(bond, L::mask(0), 0, broken_out, state::BROKEN, n);
            return (
                L::add(friction_torque, coef.zero),
                L::sub(friction_torque, coef.zero),
            );
        }
        let rel_omega = L::sub(motion.omega_j, motion.omega_i);
        let theta_old = L::select(bonding.newly, coef.zero, theta_stored);
        let theta = L::add(theta_old, L::mul(rel_omega, coef.dt));
        let k_r = L::mul(L::mul(L::mul(coef.flexure_coefficient, a_e), a_e), a_e);
        let m_elastic = L::mul(k_r, theta);
        let mut moment = m_elastic;
        if V {
            let dashpot = L::mul(L::mul(coef.viscous_time, k_r), rel_omega);
            moment = L::add(moment, dashpot);
            totals.viscous_power = L::add(
                totals.viscous_power,
                L::keep(bonding.bonded, L::mul(dashpot, rel_omega)),
            );
        }
        let moment = L::keep(bonding.bonded, moment);
        // max(T/(π a²) + 4|M|/(π a³), 2|f_t|/(π a²)) > σ_b, times π a³.
        let area = L::mul(L::mul(coef.pi, a_e), a_e);
        let normal = L::add(L::mul(tension, a_e), L::mul(coef.four, L::abs(m_elastic)));
        let shear = L::mul(L::mul(coef.two, L::abs(t.force)), a_e);
        let broke = L::and(
            bonding.bonded,
            L::gt(
                L::max(normal, shear),
                L::mul(L::mul(coef.bond_strength, area), a_e),
            ),
        );
        let survive = L::and_not(bonding.bonded, broke);
        totals.bonds += L::count(survive);
        let theta_out = L::select(
            survive,
            theta,
            L::keep(L::and_not(g.in_range, bonding.bonded), theta_stored),
        );
        store::<L, FULL>(rotation, theta_out, n);
        let broken_out = L::or(
            L::and(broke, g.touching),
            L::and(L::and(bonding.broken, g.in_range), L::ge(g.h, coef.zero)),
        );
        L::store_bytes_n(bond, survive, state::BONDED, broken_out, state::BROKEN, n);
        if !L::none(broke) {
            // ½ k_b h² + ½ k_r θ² + ½ c_m (a_e − a) ξ²: the tangential
            // spring's stiffness falls from c_m a_e to c_m a.
            let mut held = L::fma(
                coef.neg_half,
                L::mul(tension, g.h),
                L::mul(coef.half, L::mul(m_elastic, theta)),
            );
            if F {
                let share = L::mul(L::mul(coef.mindlin_c_m, L::sub(a_e, a)), t.displacement);
                held = L::fma(L::mul(coef.half, share), t.displacement, held);
            }
            totals.breakage = L::add(totals.breakage, L::keep(broke, held));
        }
        (
            L::add(friction_torque, moment),
            L::sub(friction_torque, moment),
        )
    }
}
