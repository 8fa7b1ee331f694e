//! The normal force of a chunk: Hertz with its viscous partner where the
//! pair overlaps, the bond's tension (and its partner) where a bonded pair is
//! apart, minus the Hamaker attraction.

use super::bond::Bonding;
use super::coefficients::{LaneCoefficients, Totals};
use super::laws::PairGeometry;
use crate::engine::lanes::Lanes;

/// The normal force along n on j (positive: repulsive) and the parts other
/// laws need.
pub(super) struct Normal<L: Lanes> {
    pub total: L::F,
    /// The Hertz force f_e (the Coulomb limit is μ f_e).
    pub elastic: L::F,
    /// The bond tension −k_b h ≥ 0 of stretched bonds.
    pub tension: L::F,
}

/// The normal force at approach rate `h_rate`; the dashpots' power goes to
/// `totals.viscous_power`.
#[inline(always)]
pub(super) unsafe fn normal<
    L: Lanes,
    const E: bool,
    const V: bool,
    const H: bool,
    const B: bool,
>(
    coef: &LaneCoefficients<L>,
    g: &PairGeometry<L>,
    bonding: &Bonding<L>,
    h_rate: L::F,
    totals: &mut Totals<L>,
) -> Normal<L> {
    unsafe {
        // f_e = K_H h^{3/2} (1 + c_H h).
        let elastic = if E {
            L::keep(
                g.touching,
                L::mul(
                    L::mul(L::mul(coef.hertz_stiffness, g.h), g.sqrt_h),
                    L::fma(coef.hertz_c_h, g.h, coef.one),
                ),
            )
        } else {
            coef.zero
        };
        let mut total = elastic;
        if E && V {
            // A df_e/dh ḣ, df_e/dh = K_H h^{1/2} (3/2 + (5/2) c_H h).
            let stiffness = L::mul(
                L::mul(coef.hertz_stiffness, g.sqrt_h),
                L::fma(coef.five_halves_c_h, g.h, coef.three_halves),
            );
            let dashpot = L::keep(
                g.touching,
                L::mul(L::mul(coef.viscous_time, stiffness), h_rate),
            );
            total = L::add(total, dashpot);
            // Masked after the product: ḣ is not finite in lanes without a pair.
            totals.viscous_power = L::add(
                totals.viscous_power,
                L::keep(g.touching, L::mul(dashpot, h_rate)),
            );
        }
        let mut tension = coef.zero;
        if B {
            let stretched = L::and(bonding.bonded, L::lt(g.h, coef.zero));
            tension = L::keep(stretched, L::mul(coef.neg_tension_stiffness, g.h));
            total = L::sub(total, tension);
            if V {
                let dashpot = L::keep(stretched, L::mul(coef.tension_damping, h_rate));
                total = L::add(total, dashpot);
                totals.viscous_power = L::add(
                    totals.viscous_power,
                    L::keep(stretched, L::mul(dashpot, h_rate)),
                );
            }
        }
        if H {
            total = L::sub(total, g.attraction);
        }
        Normal {
            total,
            elastic,
            tension,
        }
    }
}
