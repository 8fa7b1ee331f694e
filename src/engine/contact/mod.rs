//! The interaction laws of MODEL.md §2, one file per law, their reduced
//! coefficients, and the scalar reference of the pair kernel.
//!
//! Like the slots of LAMMPS `pair granular`, each law is a small `Copy` struct
//! of precomputed coefficients with scalar evaluation functions.
//! [`reference::pair`] composes them for one pair in the kernel's order
//! (geometry → bond classification → elastic → viscous → bond tension →
//! attraction → tangential → force and torques → flexure → bond breaking):
//! it is the readable statement of what the pair kernel (`engine::forces`)
//! computes, and `tests/engine/reference_laws.rs` holds the kernel to it pair by
//! pair over random pairs in every regime and law set. The kernel does not
//! call these functions: it evaluates the same formulas eight pairs at a time
//! on lanes (with fused multiply-adds and a few products reordered, so the
//! two agree to rounding, not bit for bit), specialised at compile time on
//! the set of laws that are on, so a law that is off costs nothing. The
//! engine uses the laws' scalar functions directly where one value is
//! needed: energies for the ledger, h_eq, the breaking stretch.

pub mod bond;
pub mod hamaker;
pub mod hertz;
pub mod mindlin;
pub mod reference;
pub mod viscous;

pub use bond::Bond;
pub use hamaker::Hamaker;
pub use hertz::Hertz;
pub use mindlin::Mindlin;
pub use viscous::Viscous;

use super::params::{BondFormation, ModelParams};
use super::units::Units;

/// Which laws are on in a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LawSet {
    pub elastic: bool,
    pub viscous: bool,
    pub friction: bool,
    pub hamaker: bool,
    pub bonds: bool,
}

impl LawSet {
    /// Every law on.
    pub const FULL: LawSet = LawSet {
        elastic: true,
        viscous: true,
        friction: true,
        hamaker: true,
        bonds: true,
    };

    /// Short description, e.g. `elastic+friction`.
    pub fn describe(&self) -> String {
        let names = [
            (self.elastic, "elastic"),
            (self.viscous, "viscous"),
            (self.friction, "friction"),
            (self.hamaker, "hamaker"),
            (self.bonds, "bonds"),
        ];
        let on: Vec<&str> = names.iter().filter(|(b, _)| *b).map(|(_, n)| *n).collect();
        if on.is_empty() {
            "none".to_string()
        } else {
            on.join("+")
        }
    }
}

/// All coefficients of a scene in reduced units (d = m = E = 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub laws: LawSet,
    pub hertz: Hertz,
    pub viscous: Viscous,
    pub mindlin: Mindlin,
    pub hamaker: Hamaker,
    pub bond: Bond,
    /// When bonds form (read by the simulation, which tells the kernel).
    pub bond_formation: BondFormation,
    /// Centre distance beyond which no law acts (units of d).
    pub cutoff: f64,
    /// Centre distance beyond which a pair neither touches nor holds a bond:
    /// 1, or 1 + the breaking stretch of a bond when bonds are on.
    pub contact_cutoff: f64,
}

impl Coefficients {
    /// Reduced coefficients of a validated model.
    pub fn new(model: &ModelParams) -> Self {
        let mat = &model.material;
        let units = Units::of(mat);
        let l = &model.laws;
        let laws = LawSet {
            elastic: l.elastic.enabled,
            viscous: l.viscous.enabled,
            friction: l.friction.enabled,
            hamaker: l.hamaker.enabled,
            bonds: l.bonds.enabled,
        };
        let nu = mat.poisson_ratio;
        let hertz = Hertz::new(nu, l.elastic.c_h);
        let viscous = if laws.viscous {
            Viscous::new(mat.shear_viscosity_pa_s, nu, units.stress_pa, units.time_s)
        } else {
            Viscous { time: 0.0 }
        };
        let mindlin = Mindlin::new(nu, mat.friction_coefficient);
        let hamaker = Hamaker::new(
            l.hamaker.constant_j / units.energy_j(),
            l.hamaker.min_gap_nm / mat.diameter_nm,
            l.hamaker.cutoff_gap_d,
        );
        let bond = Bond::new(
            nu,
            l.bonds.neck_radius_d,
            l.bonds.strength_gpa * 1e9 / units.stress_pa,
        );
        let contact_cutoff = if laws.bonds {
            1.0 + bond.breaking_stretch()
        } else {
            1.0
        };
        let mut cutoff = contact_cutoff;
        if laws.hamaker {
            cutoff = cutoff.max(hamaker.cutoff);
        }
        Coefficients {
            laws,
            hertz,
            viscous,
            mindlin,
            hamaker,
            bond,
            bond_formation: l.bonds.formation,
            cutoff,
            contact_cutoff,
        }
    }

    /// The contact force at rest of a touching pair: f_a(d + δ₀), 0 without attraction.
    pub fn contact_attraction(&self) -> f64 {
        if self.laws.hamaker {
            self.hamaker.contact_force()
        } else {
            0.0
        }
    }

    /// Equilibrium overlap h_eq where f_e(h_eq) = f_a(δ₀) (MODEL.md §3.1); 0 when
    /// either law is off. Solved by bisection to full precision.
    pub fn equilibrium_overlap(&self) -> f64 {
        let target = self.contact_attraction();
        if !self.laws.elastic || target <= 0.0 {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0f64, 0.5f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.hertz.force(mid, mid.sqrt()) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}
