//! Observables of MODEL.md §4 and the block averages that make a trajectory sample.

use serde::{Deserialize, Serialize};

use super::ledger::LedgerSample;
use super::schedule::Phase;
use super::units::Units;

/// A compensated (Neumaier) running sum: blocks reach 10⁶ steps, and a plain
/// sum would turn the mean of a constant (the density at fixed cell) into a
/// value off in the 12th digit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sum {
    sum: f64,
    compensation: f64,
}

impl Sum {
    #[inline]
    pub fn add(&mut self, v: f64) {
        let t = self.sum + v;
        if self.sum.abs() >= v.abs() {
            self.compensation += (self.sum - t) + v;
        } else {
            self.compensation += (v - t) + self.sum;
        }
        self.sum = t;
    }

    pub fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// Per-step observables, summed over a block of steps (reduced units).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BlockAccumulator {
    pub steps: u64,
    pub time: Sum,
    pub density: Sum,
    pub side: Sum,
    /// Contact stress P_ab = (1/(d L²)) Σ F_a r_b: [xx, xy, yx, yy].
    pub stress: [Sum; 4],
    /// Kinetic stress (1/(d L²)) Σ m v_a v_b: [xx, xy, yy].
    pub kinetic_stress: [Sum; 3],
    pub coordination: Sum,
    pub bonds: Sum,
    pub sliding: Sum,
    pub kinetic_energy: Sum,
    pub rotational_energy: Sum,
    /// Largest overlap over the block (a maximum, not a mean).
    pub max_overlap: f64,
}

/// One step's observables (reduced units), the input of the accumulator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepObservables {
    pub time: f64,
    pub density: f64,
    pub side: f64,
    pub stress: [f64; 4],
    pub kinetic_stress: [f64; 3],
    pub coordination: f64,
    pub bonds: f64,
    /// Contacts at the Coulomb limit.
    pub sliding: f64,
    pub kinetic_energy: f64,
    pub rotational_energy: f64,
    pub max_overlap: f64,
}

impl StepObservables {
    /// Hydrostatic pressure of the contact stress, (P_xx + P_yy)/2, units of E.
    pub fn pressure(&self) -> f64 {
        0.5 * (self.stress[0] + self.stress[3])
    }
}

impl BlockAccumulator {
    pub fn add(&mut self, o: &StepObservables) {
        self.steps += 1;
        self.time.add(o.time);
        self.density.add(o.density);
        self.side.add(o.side);
        for k in 0..4 {
            self.stress[k].add(o.stress[k]);
        }
        for k in 0..3 {
            self.kinetic_stress[k].add(o.kinetic_stress[k]);
        }
        self.coordination.add(o.coordination);
        self.bonds.add(o.bonds);
        self.sliding.add(o.sliding);
        self.kinetic_energy.add(o.kinetic_energy);
        self.rotational_energy.add(o.rotational_energy);
        self.max_overlap = self.max_overlap.max(o.max_overlap);
    }

    /// The block's mean (maximum for the overlap), converted to SI, and reset.
    pub fn take(
        &mut self,
        step: u64,
        phase: Phase,
        phase_start_time: f64,
        units: &Units,
    ) -> Sample {
        let n = self.steps.max(1) as f64;
        let mean = |v: &Sum| v.value() / n;
        let t_ns = units.time_ns();
        let mpa = |v: f64| units.stress_to_mpa(v);
        let st = self.stress.map(|v| mean(&v));
        let ks = self.kinetic_stress.map(|v| mean(&v));
        let s = Sample {
            step,
            phase,
            time_ns: mean(&self.time) * t_ns,
            phase_time_ns: (mean(&self.time) - phase_start_time) * t_ns,
            density: mean(&self.density),
            side_nm: units.length_to_nm(mean(&self.side)),
            pressure_mpa: mpa(0.5 * (st[0] + st[3])),
            stress_xx_mpa: mpa(st[0]),
            stress_yy_mpa: mpa(st[3]),
            stress_xy_mpa: mpa(0.5 * (st[1] + st[2])),
            kinetic_pressure_mpa: mpa(0.5 * (ks[0] + ks[2])),
            coordination: mean(&self.coordination),
            bonds: mean(&self.bonds),
            sliding: mean(&self.sliding),
            kinetic_energy_zj: units.energy_to_zj(mean(&self.kinetic_energy)),
            rotational_energy_zj: units.energy_to_zj(mean(&self.rotational_energy)),
            max_overlap: self.max_overlap,
            block_steps: self.steps,
            ledger: LedgerSample::default(),
        };
        *self = BlockAccumulator::default();
        s
    }
}

/// One row of a job's trajectory: block averages over the steps since the
/// previous sample (MODEL.md §3), in SI-derived units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Last step of the block (global step count).
    pub step: u64,
    pub phase: Phase,
    /// Mean time of the block since the start of the job, ns.
    pub time_ns: f64,
    /// Mean time of the block since the start of its phase, ns.
    pub phase_time_ns: f64,
    /// Mean area fraction over the block.
    pub density: f64,
    /// Mean cell side, nm.
    pub side_nm: f64,
    /// Contact part of the hydrostatic pressure (P_xx + P_yy)/2, MPa.
    pub pressure_mpa: f64,
    pub stress_xx_mpa: f64,
    pub stress_yy_mpa: f64,
    /// Symmetric part of the shear stress, (P_xy + P_yx)/2, MPa.
    pub stress_xy_mpa: f64,
    /// Kinetic part of the pressure, reported separately, MPa.
    pub kinetic_pressure_mpa: f64,
    /// Mean coordination number k_av = 2 N_c / N.
    pub coordination: f64,
    /// Mean number of bonds.
    pub bonds: f64,
    /// Mean number of contacts sliding at the Coulomb limit (0 without friction).
    pub sliding: f64,
    /// Translational kinetic energy of all particles, zJ.
    pub kinetic_energy_zj: f64,
    /// Rotational kinetic energy of all particles, zJ.
    pub rotational_energy_zj: f64,
    /// Largest overlap h/d over the block.
    pub max_overlap: f64,
    /// Number of steps averaged.
    pub block_steps: u64,
    /// The energy ledger at the block's last step (not a mean).
    pub ledger: LedgerSample,
}

impl Sample {
    /// Column names of [`Sample::csv_row`]: the trajectory's, then the ledger's.
    pub const CSV_HEADER: &'static str = concat!(
        "step,phase,time_ns,phase_time_ns,density,side_nm,pressure_mpa,stress_xx_mpa,stress_yy_mpa,stress_xy_mpa,kinetic_pressure_mpa,coordination,bonds,kinetic_energy_zj,rotational_energy_zj,max_overlap,block_steps,sliding",
        ",work_zj,viscous_zj,slip_zj,breakage_zj,held_kinetic_zj,held_normal_zj,held_tangential_zj,held_bond_zj,held_hamaker_zj,imbalance_zj"
    );

    /// The sample as one CSV row (trajectory, then ledger); floats in
    /// shortest round-trip form, so the text is as deterministic as the numbers.
    pub fn csv_row(&self) -> String {
        format!("{},{}", self.trajectory_row(), self.ledger.csv_fields())
    }

    /// The trajectory's columns only (the first eighteen of [`Sample::CSV_HEADER`]):
    /// what tests/engine/golden.rs pins.
    pub fn trajectory_row(&self) -> String {
        format!(
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e}",
            self.step,
            self.phase,
            self.time_ns,
            self.phase_time_ns,
            self.density,
            self.side_nm,
            self.pressure_mpa,
            self.stress_xx_mpa,
            self.stress_yy_mpa,
            self.stress_xy_mpa,
            self.kinetic_pressure_mpa,
            self.coordination,
            self.bonds,
            self.kinetic_energy_zj,
            self.rotational_energy_zj,
            self.max_overlap,
            self.block_steps,
            self.sliding
        )
    }
}
