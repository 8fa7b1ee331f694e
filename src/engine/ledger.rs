//! The energy ledger of a job: the work the compression does on the
//! particles, the energy they hold, and what each dissipative law took.
//!
//! With peculiar velocities and the affine rescale of positions (sim/mod.rs),
//! the rescale by L'/L changes only the separations, and the work it does is
//! (1 − L'/L) Σ_pairs F·r = −p_c dA/2 per step (the contact virial; the
//! kinetic stress does no work on peculiar velocities). The dashpots see the
//! whole approach rate, affine part included, so their dissipation includes
//! the work the rescale does on them. The balance
//!
//! W = (E − E₀) + D_viscous + D_slip + D_breakage
//!
//! closes up to the integrator's error and two effects of the model that
//! are not dissipation: the tangential spring's stiffness c_m a changes with
//! the overlap at fixed ξ (incremental Mindlin stores or releases ½ ξ² Δk_t
//! that no force paid for), and likewise the bond's flexural stiffness k_r ∝
//! a_e³ once a > a_b. Both are in the imbalance; docs/MODEL.md §7 gives
//! their measured size.

use serde::{Deserialize, Serialize};

use super::contact::bond::state;
use super::contact::Coefficients;
use super::forces::Dissipation;
use super::neighbor::PairList;
use super::observe::Sum;
use super::units::Units;

/// The energy the particles hold, by kind (units of E d³).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Held {
    /// Translational and rotational kinetic energy (full-step velocities).
    pub kinetic: f64,
    pub rotational: f64,
    /// Hertz: ∫₀ʰ f_e per overlapping pair.
    pub normal: f64,
    /// Tangential springs: ½ c_m a ξ² (a_e for a bond).
    pub tangential: f64,
    /// Bonds: ½ k_b h² of stretched bonds and ½ k_r θ_r².
    pub bond: f64,
    /// Hamaker potential of the shifted, capped force (negative).
    pub hamaker: f64,
}

impl Held {
    pub fn total(&self) -> f64 {
        self.kinetic + self.rotational + self.normal + self.tangential + self.bond + self.hamaker
    }

    /// The potential energy of the pairs in `pairs` at positions `x`, `y`,
    /// with the kinetic parts given.
    pub fn of(
        c: &Coefficients,
        pairs: &PairList,
        (x, y, side): (&[f64], &[f64], f64),
        (kinetic, rotational): (f64, f64),
    ) -> Self {
        let mut held = Held {
            kinetic,
            rotational,
            ..Held::default()
        };
        let l = c.laws;
        let distance = |i: u32, j: u32, kx: f64, ky: f64| {
            let (i, j) = (i as usize, j as usize);
            let dx = x[j] - x[i] + kx * side;
            let dy = y[j] - y[i] + ky * side;
            (dx * dx + dy * dy).sqrt()
        };
        for k in 0..pairs.len() {
            let r = distance(pairs.i[k], pairs.j[k], pairs.image_x[k], pairs.image_y[k]);
            if r >= c.cutoff {
                continue;
            }
            let h = 1.0 - r;
            if l.elastic {
                held.normal += c.hertz.energy(h);
            }
            if l.hamaker {
                held.hamaker += c.hamaker.energy(r);
            }
            let bonded = l.bonds && pairs.bond[k] == state::BONDED;
            let a = 0.5 * h.max(0.0).sqrt();
            let a_e = a.max(c.bond.neck_radius);
            if l.friction && (h > 0.0 || bonded) {
                let arm = if bonded { a_e } else { a };
                held.tangential += 0.5 * c.mindlin.c_m * arm * pairs.tangential[k].powi(2);
            }
            if bonded {
                if h < 0.0 {
                    held.bond += 0.5 * c.bond.tension_stiffness * h * h;
                }
                held.bond += 0.5 * c.bond.flexure_stiffness(a_e) * pairs.rotation[k].powi(2);
            }
        }
        if l.hamaker {
            let f = &pairs.far;
            for k in 0..f.len() {
                let r = distance(f.i[k], f.j[k], f.image_x[k], f.image_y[k]);
                if r < c.cutoff {
                    held.hamaker += c.hamaker.energy(r);
                }
            }
        }
        held
    }
}

/// The running account of a job (units of E d³), kept with its state and
/// written in its checkpoints.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Ledger {
    /// The step from which it counts: 0, unless the job was resumed from a
    /// checkpoint written before the ledger existed.
    pub since_step: u64,
    /// What the particles held then.
    pub initial: Held,
    /// Work done on the particles by the compression.
    pub work: Sum,
    pub viscous: Sum,
    pub slip: Sum,
    pub breakage: Sum,
    /// Σ F·r of the last evaluation (the trapezoid of the work's quadrature).
    pub last_virial_trace: f64,
}

impl Ledger {
    /// A ledger that starts at `step` with the particles holding `held` and
    /// the contact virial trace Σ F·r at `virial_trace`.
    pub fn starting(step: u64, held: Held, virial_trace: f64) -> Self {
        Ledger {
            since_step: step,
            initial: held,
            last_virial_trace: virial_trace,
            ..Ledger::default()
        }
    }

    /// Book one step: the rescale by `ratio` = L'/L, the contact virial trace
    /// Σ F·r after it, and what the dissipative laws took. The rescale acts
    /// between two evaluations, so its work takes the mean of their virials
    /// (the trapezoid): the virial after it alone overstates the work by
    /// about ε ∂ln(Σ F·r)/∂ε / 2 per step, a first-order error in dt at a
    /// fixed physical rate (measured +0.57 % of W at dt = 0.04 T without
    /// friction, halving with dt).
    #[inline]
    pub fn book(&mut self, ratio: f64, virial_trace: f64, d: &Dissipation) {
        if ratio != 1.0 {
            self.work
                .add((1.0 - ratio) * 0.5 * (self.last_virial_trace + virial_trace));
        }
        self.last_virial_trace = virial_trace;
        if d.viscous != 0.0 {
            self.viscous.add(d.viscous);
        }
        if d.slip != 0.0 {
            self.slip.add(d.slip);
        }
        if d.breakage != 0.0 {
            self.breakage.add(d.breakage);
        }
    }

    /// Dissipated so far, all laws.
    pub fn dissipated(&self) -> f64 {
        self.viscous.value() + self.slip.value() + self.breakage.value()
    }

    /// W − (E − E₀) − D with the particles holding `now`.
    pub fn imbalance(&self, now: &Held) -> f64 {
        self.work.value() - (now.total() - self.initial.total()) - self.dissipated()
    }

    /// The imbalance over the largest of |W|, D and |E| (the scale of the
    /// energy that flowed; 0 when nothing did): the accuracy figure.
    pub fn relative_imbalance(&self, now: &Held) -> f64 {
        let scale = self
            .work
            .value()
            .abs()
            .max(self.dissipated())
            .max(now.total().abs());
        if scale > 0.0 {
            self.imbalance(now) / scale
        } else {
            0.0
        }
    }

    /// The account at a sample, in zJ.
    pub fn sample(&self, now: &Held, units: &Units) -> LedgerSample {
        let zj = |v: f64| units.energy_to_zj(v);
        LedgerSample {
            work_zj: zj(self.work.value()),
            viscous_zj: zj(self.viscous.value()),
            slip_zj: zj(self.slip.value()),
            breakage_zj: zj(self.breakage.value()),
            held_kinetic_zj: zj(now.kinetic + now.rotational),
            held_normal_zj: zj(now.normal),
            held_tangential_zj: zj(now.tangential),
            held_bond_zj: zj(now.bond),
            held_hamaker_zj: zj(now.hamaker),
            imbalance_zj: zj(self.imbalance(now)),
        }
    }
}

/// The ledger at the last step of a sample's block (not a block mean), in
/// zJ, counted from the start of the job. W − ΔE − D = imbalance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LedgerSample {
    /// Work done by the compression so far.
    pub work_zj: f64,
    /// Dissipated so far by the dashpots, by Coulomb slip, by broken bonds.
    pub viscous_zj: f64,
    pub slip_zj: f64,
    pub breakage_zj: f64,
    /// Held now: kinetic (translational + rotational), Hertz, tangential
    /// springs, bonds, Hamaker.
    pub held_kinetic_zj: f64,
    pub held_normal_zj: f64,
    pub held_tangential_zj: f64,
    pub held_bond_zj: f64,
    pub held_hamaker_zj: f64,
    /// W − (E − E₀) − D.
    pub imbalance_zj: f64,
}

impl LedgerSample {
    /// The fields in the order of their columns in `Sample::CSV_HEADER`.
    pub fn fields(&self) -> [f64; 10] {
        [
            self.work_zj,
            self.viscous_zj,
            self.slip_zj,
            self.breakage_zj,
            self.held_kinetic_zj,
            self.held_normal_zj,
            self.held_tangential_zj,
            self.held_bond_zj,
            self.held_hamaker_zj,
            self.imbalance_zj,
        ]
    }

    /// The fields as CSV, shortest round-trip form.
    pub fn csv_fields(&self) -> String {
        self.fields()
            .iter()
            .map(|v| format!("{v:e}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}
