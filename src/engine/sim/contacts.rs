//! The force of every pair of the lists at the last evaluation, pair by pair,
//! from the pair kernel itself (for snapshots and pictures; issue 17).
//!
//! Each pair is evaluated alone, as a list of one pair between two particles,
//! with the step's inputs and the history advanced by dt = 0, on copies: the
//! state is not touched and the step is not changed (nothing here runs unless
//! asked for). What makes it the last evaluation's force and not merely a
//! force of the state:
//!
//! - the velocities are the half-step ones the step evaluated its forces
//!   with, v − (dt/2) F/m (the full-step kick undone, to the last bit or so);
//! - the strain rate is that of the last step (the compression's, if the
//!   last step was one of it, even when the phase has just ended);
//! - the stored history is the history the step wrote: ξ after its update
//!   and cut, θ_r, the bond state. A pair that stuck keeps ξ_trial, which a
//!   dt = 0 evaluation uses as is. A pair that slid keeps the cut
//!   ξ = ±μ f_e/(c_m a), at which the kernel's test |c_m a ξ| > μ f_e may go
//!   either way by rounding, while the step took the sliding branch, whose
//!   force ±μ f_e depends on the geometry only: so every frictional pair is
//!   first evaluated with ξ pushed beyond any cut (±`f64::MAX`, the sign of
//!   the stored ξ); if the kernel then writes back exactly the stored ξ, the
//!   pair slid in the step and that sliding evaluation is its force.
//!
//! One difference remains: a bond that broke in the last step (also one that
//! formed and broke in it) had its bond's laws in that step's force (its
//! tension, the neck's tangential stiffness, no Coulomb limit) but is stored
//! broken, so its force here is that of an unbonded pair.

use super::{Simulation, INERTIA};
use crate::engine::contact::bond::state;
use crate::engine::forces::{self, Kinematics, Loads, PairStep, ParticleSums};
use crate::engine::neighbor::PairList;
use crate::engine::schedule::Phase;

/// The force between the two particles of one pair of the lists at the last
/// evaluation (reduced units: force E d², length d).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce {
    /// The particles, i < j.
    pub i: usize,
    pub j: usize,
    /// The image of j the pair interacts through, in cell sides, relative to
    /// the stored (unwrapped) positions: x_j − x_i + image_x L.
    pub image_x: f64,
    pub image_y: f64,
    /// The force on j, and the force on i as the kernel summed it (−F_j:
    /// Newton's third law, which the kernel keeps bit for bit).
    pub force_on_j: [f64; 2],
    pub force_on_i: [f64; 2],
    /// The normal force f_n = F_j · n, n the unit vector from i to j:
    /// positive when repulsive (it includes the dashpots, a bond's tension
    /// with a minus sign and the Hamaker attraction with a minus sign).
    pub normal: f64,
    /// The tangential force f_t: F_j = f_n n − f_t t with t = (−n_y, n_x)
    /// (the kernel's convention; −f_t t acts on j, +f_t t on i).
    pub tangential: f64,
    /// Overlap h = 1 − r (negative: a gap).
    pub overlap: f64,
    /// Whether the pair touches (h > 0) or is bonded: a contact.
    pub contact: bool,
    /// Whether the pair is bonded after the last step.
    pub bonded: bool,
}

impl Simulation {
    /// Every pair of the Verlet lists (the near ones, then the far ones) that
    /// exerts a force or is in contact, with its force at the last
    /// evaluation (see the module's comment). Σ of the forces on a particle
    /// is its total force `state().fx, fy` up to rounding. O(pairs); it
    /// allocates; the state is not changed.
    pub fn pair_forces(&self) -> Vec<PairForce> {
        let st = &self.state;
        let kicked = st.step > 0;
        let half = 0.5 * self.dt;
        let half_rot = half / INERTIA;
        let velocity = |k: usize| {
            if kicked {
                (
                    st.vx[k] - half * st.fx[k],
                    st.vy[k] - half * st.fy[k],
                    st.omega[k] - half_rot * st.torque[k],
                )
            } else {
                (st.vx[k], st.vy[k], st.omega[k])
            }
        };
        let step = PairStep {
            history_dt: 0.0,
            strain_rate: self.last_strain_rate(),
            side: st.side,
            bonds_form: false,
        };
        let friction = self.coefficients.laws.friction;
        let mut sums = ParticleSums::default();
        // Evaluate one pair between particles 0 (i) and 1 (j): the forces on
        // i and j and the ξ the kernel wrote back.
        let mut one = |i: usize, j: usize, pair: &PairList| -> ([[f64; 2]; 2], f64) {
            let (vi, vj) = (velocity(i), velocity(j));
            let (x, y) = ([st.x[i], st.x[j]], [st.y[i], st.y[j]]);
            let (vx, vy, omega) = ([vi.0, vj.0], [vi.1, vj.1], [vi.2, vj.2]);
            let (mut fx, mut fy, mut torque) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            let mut list = pair.clone();
            forces::compute_on(
                self.backend,
                &self.coefficients,
                &step,
                &Kinematics {
                    x: &x,
                    y: &y,
                    vx: &vx,
                    vy: &vy,
                    omega: &omega,
                },
                &mut list,
                &mut Loads {
                    fx: &mut fx,
                    fy: &mut fy,
                    torque: &mut torque,
                    sums: &mut sums,
                },
            );
            (
                [[fx[0], fy[0]], [fx[1], fy[1]]],
                list.tangential.first().copied().unwrap_or(0.0),
            )
        };
        let p = &st.pairs;
        let mut out = Vec::new();
        for k in 0..p.len() {
            let (i, j) = (p.i[k] as usize, p.j[k] as usize);
            let xi = p.tangential[k];
            let mut pair = PairList {
                i: vec![0],
                j: vec![1],
                image_x: vec![p.image_x[k]],
                image_y: vec![p.image_y[k]],
                tangential: vec![xi],
                bond: vec![p.bond[k]],
                rotation: vec![p.rotation[k]],
                far: Default::default(),
            };
            let mut force = None;
            if friction {
                pair.tangential[0] = f64::MAX.copysign(xi);
                let (f, written) = one(i, j, &pair);
                if written.to_bits() == xi.to_bits() {
                    force = Some(f);
                }
                pair.tangential[0] = xi;
            }
            let force = force.unwrap_or_else(|| one(i, j, &pair).0);
            let bonded = p.bond[k] == state::BONDED;
            if let Some(pf) =
                self.pair_force(i, j, (p.image_x[k], p.image_y[k]), force, bonded, false)
            {
                out.push(pf);
            }
        }
        let f = &p.far;
        for k in 0..f.len() {
            let (i, j) = (f.i[k] as usize, f.j[k] as usize);
            let mut pair = PairList::default();
            pair.far.i.push(0);
            pair.far.j.push(1);
            pair.far.image_x.push(f.image_x[k]);
            pair.far.image_y.push(f.image_y[k]);
            let force = one(i, j, &pair).0;
            if let Some(pf) =
                self.pair_force(i, j, (f.image_x[k], f.image_y[k]), force, false, true)
            {
                out.push(pf);
            }
        }
        out
    }

    /// A pair's record from its force on j, if it is a contact or exerts a
    /// force (far pairs never touch).
    fn pair_force(
        &self,
        i: usize,
        j: usize,
        (image_x, image_y): (f64, f64),
        [force_on_i, force_on_j]: [[f64; 2]; 2],
        bonded: bool,
        far: bool,
    ) -> Option<PairForce> {
        let st = &self.state;
        let dx = image_x.mul_add(st.side, st.x[j] - st.x[i]);
        let dy = image_y.mul_add(st.side, st.y[j] - st.y[i]);
        let r = dx.hypot(dy);
        let (nx, ny) = (dx / r, dy / r);
        let overlap = 1.0 - r;
        let contact = !far && (overlap > 0.0 || bonded);
        if !contact && force_on_j == [0.0, 0.0] {
            return None;
        }
        let [fx, fy] = force_on_j;
        Some(PairForce {
            i,
            j,
            image_x,
            image_y,
            force_on_j,
            force_on_i,
            normal: fx * nx + fy * ny,
            tangential: fx * ny - fy * nx,
            overlap,
            contact,
            bonded,
        })
    }

    /// The imposed strain rate of the last step (0 before the first): the
    /// compression's when the last step was one of it, also when it ended
    /// the compression and the phase has moved on.
    fn last_strain_rate(&self) -> f64 {
        let st = &self.state;
        if st.step == 0 {
            return 0.0;
        }
        let order = [
            Phase::PreRelax,
            Phase::Compression,
            Phase::PostRelax,
            Phase::Done,
        ];
        let at = order.iter().position(|&p| p == st.phase).unwrap_or(0);
        // The phase of the last step and its phase step: the current one if
        // it has begun, else the last step of the non-empty phase before it.
        let (phase, phase_step) = if st.phase_step > 0 {
            (st.phase, st.phase_step - 1)
        } else {
            match order[..at].iter().rev().find(|&&p| self.plan.steps(p) > 0) {
                Some(&p) => (p, self.plan.steps(p) - 1),
                None => return 0.0,
            }
        };
        if phase == Phase::Compression {
            self.plan.compression.strain_rate(phase_step, self.dt)
        } else {
            0.0
        }
    }
}
