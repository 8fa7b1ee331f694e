//! Probes of a simulation for tests and benchmarks: energies, momentum, the
//! backend of the pair kernel, and the forces recomputed with another list.

use super::Simulation;
use crate::engine::forces::{self, Loads, PairStep, ParticleSums};
use crate::engine::lanes::Backend;
use crate::engine::neighbor::{nearest_image, NeighborSearch, PairList};

impl Simulation {
    /// Potential energy of the conservative laws (Hertz and Hamaker), E d³.
    /// Bond and friction springs are not included.
    pub fn potential_energy(&self) -> f64 {
        let held = self.held();
        held.normal + held.hamaker
    }

    /// Translational + rotational kinetic energy at full-step velocities, E d³.
    pub fn kinetic_energy(&self) -> f64 {
        self.state.last.kinetic_energy + self.state.last.rotational_energy
    }

    /// Total linear momentum (reduced units, m = 1).
    pub fn momentum(&self) -> [f64; 2] {
        [self.state.vx.iter().sum(), self.state.vy.iter().sum()]
    }

    /// The lanes that run the pair kernel ([`Backend::detect`] by default).
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Run the pair kernel on `backend` from now on. Every backend gives the
    /// same bits (tests compare them); this exists for those tests and for
    /// benchmarks. Panics if the CPU does not support it.
    pub fn set_backend(&mut self, backend: Backend) {
        assert!(
            Backend::available().contains(&backend),
            "{backend:?} is not supported by this CPU"
        );
        self.backend = backend;
    }

    /// Forces on every particle recomputed from the current state with the
    /// Verlet list (`all_pairs = false`) or with a brute-force list of all
    /// pairs in range carrying the same history (`all_pairs = true`); the state
    /// is not changed. For testing the neighbour search.
    pub fn forces_with(&self, all_pairs: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let st = &self.state;
        let n = st.x.len();
        let mut pairs = if all_pairs {
            let mut list = PairList::default();
            let (mut x, mut y) = (st.x.clone(), st.y.clone());
            // All pairs within the list range, history from the Verlet list.
            let mut all = NeighborSearch::default();
            // A range of half the cell catches every pair that can interact.
            all.rebuild(
                &mut x,
                &mut y,
                st.side,
                0.5 * st.side,
                f64::INFINITY,
                &mut list,
            );
            let mut lookup = std::collections::HashMap::new();
            for k in 0..st.pairs.len() {
                lookup.insert((st.pairs.i[k], st.pairs.j[k]), k);
            }
            for k in 0..list.len() {
                // Images refer to the wrapped copy: recompute them for the unwrapped state.
                let (i, j) = (list.i[k] as usize, list.j[k] as usize);
                let (_, kx) = nearest_image(st.x[j] - st.x[i], st.side);
                let (_, ky) = nearest_image(st.y[j] - st.y[i], st.side);
                list.image_x[k] = kx;
                list.image_y[k] = ky;
                if let Some(&q) = lookup.get(&(list.i[k], list.j[k])) {
                    list.tangential[k] = st.pairs.tangential[q];
                    list.bond[k] = st.pairs.bond[q];
                    list.rotation[k] = st.pairs.rotation[q];
                }
            }
            list
        } else {
            st.pairs.clone()
        };
        let (mut fx, mut fy, mut tq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        forces::compute_on(
            self.backend,
            &self.coefficients,
            &PairStep {
                history_dt: self.dt,
                strain_rate: 0.0,
                side: st.side,
                bonds_form: self.coefficients.bond_formation.bonds_new_contacts(),
            },
            &st.kinematics(),
            &mut pairs,
            &mut Loads {
                fx: &mut fx,
                fy: &mut fy,
                torque: &mut tq,
                sums: &mut ParticleSums::default(),
            },
        );
        (fx, fy, tq)
    }
}
