//! The coefficients of one evaluation, splat into lanes once, and the
//! kernel's running totals.

use super::geometry::hamaker_denominator;
use super::{Dissipation, PairStats, Step};
use crate::engine::lanes::{self, Lanes};

/// The coefficients of a step, one per lane (reduced units).
pub(super) struct LaneCoefficients<L: Lanes> {
    /// Whether unbonded touching pairs bond in this evaluation.
    pub bonds_form: bool,
    pub zero: L::F,
    pub one: L::F,
    pub half: L::F,
    pub neg_half: L::F,
    pub two: L::F,
    pub four: L::F,
    pub pi: L::F,
    pub infinity: L::F,
    /// Cell side.
    pub side: L::F,
    /// Square of the interaction range (contact or attraction).
    pub cutoff2: L::F,
    /// The affine compression rate ε̇, in the approach rate ḣ.
    pub strain_rate: L::F,
    /// Time by which the history advances.
    pub dt: L::F,
    /// Hertz: K_H and c_H of f_e = K_H h^{3/2} (1 + c_H h).
    pub hertz_stiffness: L::F,
    pub hertz_c_h: L::F,
    /// The normal stiffness df_e/dh = K_H h^{1/2} (3/2 + (5/2) c_H h): 5/2 c_H and 3/2.
    pub five_halves_c_h: L::F,
    pub three_halves: L::F,
    /// Viscous time A: a dashpot is A times the stiffness of its spring.
    pub viscous_time: L::F,
    /// Hamaker: A_H, the capped distance d + δ₀, the denominator D there,
    /// the cutoff distance and the force there (subtracted everywhere).
    pub hamaker_constant: L::F,
    pub hamaker_min_distance: L::F,
    pub hamaker_denominator_at_min: L::F,
    pub hamaker_cutoff: L::F,
    pub hamaker_shift: L::F,
    /// Mindlin: k_t = c_m a, the friction coefficient μ, and the slip
    /// displacement μ f_e/(c_m a) = (2μK_H/c_m) h (1 + c_H h): 2μK_H/c_m.
    pub mindlin_c_m: L::F,
    pub mu: L::F,
    pub slip_per_overlap: L::F,
    /// Bonds: neck radius a_b, −k_b, A k_b, (2/3)/(1 − ν²) of k_r, σ_b.
    pub neck_radius: L::F,
    pub neg_tension_stiffness: L::F,
    pub tension_damping: L::F,
    pub flexure_coefficient: L::F,
    pub bond_strength: L::F,
}

impl<L: Lanes> LaneCoefficients<L> {
    #[inline(always)]
    pub unsafe fn new(step: &Step) -> Self {
        let c = step.c;
        let s = |v: f64| unsafe { L::splat(v) };
        let hz = c.hertz;
        let visc = c.viscous.time;
        let ml = c.mindlin;
        let hm = c.hamaker;
        let bd = c.bond;
        LaneCoefficients {
            bonds_form: step.pair.bonds_form,
            zero: s(0.0),
            one: s(1.0),
            half: s(0.5),
            neg_half: s(-0.5),
            two: s(2.0),
            four: s(4.0),
            pi: s(std::f64::consts::PI),
            infinity: s(f64::INFINITY),
            side: s(step.pair.side),
            cutoff2: s(c.cutoff * c.cutoff),
            strain_rate: s(step.pair.strain_rate),
            dt: s(step.pair.history_dt),
            hertz_stiffness: s(hz.stiffness),
            hertz_c_h: s(hz.c_h),
            five_halves_c_h: s(2.5 * hz.c_h),
            three_halves: s(1.5),
            viscous_time: s(visc),
            hamaker_constant: s(hm.constant),
            hamaker_min_distance: s(hm.min_distance),
            hamaker_denominator_at_min: unsafe { hamaker_denominator::<L>(s(hm.min_distance)) },
            hamaker_cutoff: s(hm.cutoff),
            hamaker_shift: s(hm.shift),
            mindlin_c_m: s(ml.c_m),
            mu: s(ml.mu),
            slip_per_overlap: s(2.0 * ml.mu * hz.stiffness / ml.c_m),
            neck_radius: s(bd.neck_radius),
            neg_tension_stiffness: s(-bd.tension_stiffness),
            tension_damping: s(visc * bd.tension_stiffness),
            flexure_coefficient: s(bd.flexure_coefficient),
            bond_strength: s(bd.strength),
        }
    }
}

/// Running sums of the kernel, per lane: the virial, the largest overlap,
/// the energy the dissipative laws took (the dashpots' as a power, multiplied
/// by dt once, at the end), and the counts.
pub(super) struct Totals<L: Lanes> {
    pub virial_xx: L::F,
    pub virial_xy: L::F,
    pub virial_yx: L::F,
    pub virial_yy: L::F,
    pub max_overlap: L::F,
    /// Σ dashpot force × its rate.
    pub viscous_power: L::F,
    /// Σ limit force × slip.
    pub slip: L::F,
    /// Σ energy of the bonds that broke.
    pub breakage: L::F,
    pub contacts: u32,
    pub bonds: u32,
    pub sliding: u32,
}

impl<L: Lanes> Totals<L> {
    #[inline(always)]
    pub unsafe fn new() -> Self {
        let zero = unsafe { L::splat(0.0) };
        Totals {
            virial_xx: zero,
            virial_xy: zero,
            virial_yx: zero,
            virial_yy: zero,
            max_overlap: zero,
            viscous_power: zero,
            slip: zero,
            breakage: zero,
            contacts: 0,
            bonds: 0,
            sliding: 0,
        }
    }

    /// Add a chunk's pair forces on j (`fx`, `fy`) at separations (`dx`, `dy`) to the virial.
    #[inline(always)]
    pub unsafe fn add_virial(&mut self, fx: L::F, fy: L::F, dx: L::F, dy: L::F) {
        unsafe {
            self.virial_xx = L::fma(fx, dx, self.virial_xx);
            self.virial_xy = L::fma(fx, dy, self.virial_xy);
            self.virial_yx = L::fma(fy, dx, self.virial_yx);
            self.virial_yy = L::fma(fy, dy, self.virial_yy);
        }
    }

    /// The totals of the lanes, for a step of history `dt`.
    #[inline(always)]
    pub unsafe fn finish(self, dt: f64) -> PairStats {
        unsafe {
            let sum = |v: L::F| lanes::sum8(L::to_array(v));
            let max_overlap =
                L::to_array(self.max_overlap)
                    .iter()
                    .fold(0.0f64, |a, &b| if b > a { b } else { a });
            PairStats {
                virial: [
                    sum(self.virial_xx),
                    sum(self.virial_xy),
                    sum(self.virial_yx),
                    sum(self.virial_yy),
                ],
                contacts: self.contacts,
                bonds: self.bonds,
                sliding: self.sliding,
                max_overlap,
                dissipation: Dissipation {
                    viscous: sum(self.viscous_power) * dt,
                    slip: sum(self.slip),
                    breakage: sum(self.breakage),
                },
            }
        }
    }
}
