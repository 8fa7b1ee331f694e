//! One job of MODEL.md §3: the state, velocity-Verlet stepping with the affine
//! compression, the phases, sampling, instability checks and checkpoints.

mod checkpoint;
mod contacts;
mod plan;
mod probes;
mod snapshots;

pub use contacts::PairForce;
pub use plan::PhasePlan;
pub use snapshots::{LogTimes, SnapshotCursor, SnapshotPoint, SnapshotRequest, MAX_SNAPSHOTS};

use serde::{Deserialize, Serialize};

use super::contact::Coefficients;
use super::forces::{self, Kinematics, Loads, PairStats, PairStep, ParticleSums};
use super::init;
use super::lanes::Backend;
use super::ledger::{Held, Ledger};
use super::neighbor::{NeighborSearch, PairList};
use super::observe::{BlockAccumulator, Sample, StepObservables};
use super::params::{InitialStructure, JobParams};
use super::schedule::{self, Phase};
use super::units::Units;
use super::valid::{IntoValid, ValidParams};
use super::EngineError;

/// Moment of inertia of a sphere about a diameter, J = m d²/10, reduced units.
const INERTIA: f64 = 0.1;

/// Positions and velocities of a scene given by hand (reduced units).
#[derive(Clone, Debug, PartialEq)]
pub struct Structure {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub omega: Vec<f64>,
    /// Side of the periodic cell.
    pub side: f64,
}

impl Structure {
    /// Particles at rest at the given positions.
    pub fn at_rest(x: Vec<f64>, y: Vec<f64>, side: f64) -> Self {
        let n = x.len();
        Structure {
            x,
            y,
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            omega: vec![0.0; n],
            side,
        }
    }
}

/// Everything that evolves in a job; serialised whole in a checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    /// Rotation angle of each particle, rad.
    pub angle: Vec<f64>,
    /// Angular velocity, rad per T.
    pub omega: Vec<f64>,
    /// Forces and torques of the last evaluation (needed by the next half kick).
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    pub torque: Vec<f64>,
    /// Side of the periodic square cell.
    pub side: f64,
    pub pairs: PairList,
    /// Positions and side at the last list build (rebuild criterion).
    pub build_x: Vec<f64>,
    pub build_y: Vec<f64>,
    pub build_side: f64,
    /// Steps done since the start of the job.
    pub step: u64,
    pub phase: Phase,
    /// Steps done in the current phase.
    pub phase_step: u64,
    /// Time (reduced) at which the current phase began.
    pub phase_start_time: f64,
    /// Index of the next sample point of the current phase.
    pub next_sample: usize,
    pub block: BlockAccumulator,
    /// Neighbour-list builds so far.
    pub rebuilds: u64,
    /// Side of the cell when the job started (the compression starts from it).
    pub initial_side: f64,
    /// Observables of the last step.
    pub last: StepObservables,
}

/// What a call to [`Simulation::run`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunStatus {
    pub steps: u64,
    /// The phase now (after the last step).
    pub phase: Phase,
    /// Whether the run stopped because a phase ended.
    pub phase_ended: bool,
}

impl State {
    /// The pair kernel's read-only view of the particles.
    pub fn kinematics(&self) -> Kinematics<'_> {
        Kinematics {
            x: &self.x,
            y: &self.y,
            vx: &self.vx,
            vy: &self.vy,
            omega: &self.omega,
        }
    }
}

/// The largest contact stress a step may reach, in units of E (see
/// `check_stability`).
const ABSURD_STRESS: f64 = 100.0;

/// Particle-steps per call to [`Simulation::run`] that callers aim for: about
/// 0.1 s of work, so that stop requests, checkpoint deadlines and progress
/// bars are served promptly (see [`Simulation::chunk_steps`]).
pub const CHUNK_PARTICLE_STEPS: u64 = 2_000_000;

/// One job of the protocol: parameters, coefficients, state and scratch.
#[derive(Clone, Debug)]
pub struct Simulation {
    params: ValidParams,
    coefficients: Coefficients,
    /// Time step in T.
    dt: f64,
    /// Verlet-list range: interaction cutoff + skin.
    list_range: f64,
    plan: PhasePlan,
    state: State,
    search: NeighborSearch,
    /// Which lanes run the pair kernel (same bits on every backend).
    backend: Backend,
    /// The energy account since the start of the job.
    ledger: Ledger,
    /// The pair kernel's per-particle sums, kept between steps.
    sums: ParticleSums,
}

impl Simulation {
    /// A job from its parameters (a [`ValidParams`], or a `&JobParams`
    /// validated here): grow the initial structure, build the neighbour list
    /// and evaluate the initial forces.
    pub fn new<'a>(params: impl IntoValid<'a>) -> Result<Self, EngineError> {
        let params = params.into_valid()?;
        if let InitialStructure::File(f) = &params.protocol.initial_structure {
            let Some(structure) = &f.loaded else {
                return Err(EngineError::Structure(format!(
                    "{}: the initial structure file was not read (structure_io::load reads it)",
                    f.path
                )));
            };
            return Self::start(&params, Structure::clone(structure));
        }
        let coefficients = Coefficients::new(&params.model);
        let side = schedule::side_for_density(params.particles, params.protocol.initial_density);
        let bond_distance = 1.0 - coefficients.equilibrium_overlap();
        let (x, y) = init::build(
            &params.protocol.initial_structure,
            params.particles,
            side,
            bond_distance,
            params.seed,
        )?;
        Self::start(&params, Structure::at_rest(x, y, side))
    }

    /// A job that starts from a given structure instead of growing one; the
    /// protocol's initial density is replaced by that of `structure.side`,
    /// and the parameters so changed are validated (once: the set given is
    /// not a job's until its density is the structure's).
    pub fn with_structure(params: &JobParams, structure: Structure) -> Result<Self, EngineError> {
        let n = structure.x.len();
        let mut params = params.clone();
        params.protocol.initial_density = schedule::density_of(n, structure.side);
        Self::start(&ValidParams::new(params)?, structure)
    }

    /// Put a structure of validated parameters into a fresh state.
    fn start(params: &ValidParams, structure: Structure) -> Result<Self, EngineError> {
        let n = structure.x.len();
        if n != params.particles
            || [&structure.y, &structure.vx, &structure.vy, &structure.omega]
                .iter()
                .any(|v| v.len() != n)
        {
            return Err(EngineError::Structure(format!(
                "structure has {} positions, parameters say {} particles",
                n, params.particles
            )));
        }
        let side = structure.side;
        let state = State {
            x: structure.x,
            y: structure.y,
            vx: structure.vx,
            vy: structure.vy,
            angle: vec![0.0; n],
            omega: structure.omega,
            fx: vec![0.0; n],
            fy: vec![0.0; n],
            torque: vec![0.0; n],
            side,
            pairs: PairList::default(),
            build_x: Vec::new(),
            build_y: Vec::new(),
            build_side: side,
            step: 0,
            phase: Phase::PreRelax,
            phase_step: 0,
            phase_start_time: 0.0,
            next_sample: 0,
            block: BlockAccumulator::default(),
            rebuilds: 0,
            initial_side: side,
            last: StepObservables::default(),
        };
        let mut sim = Self::assemble(params, state)?;
        sim.skip_empty_phases();
        sim.rebuild();
        // The forces of the initial state; the contact history starts at zero
        // (no time has passed), so it is advanced by dt = 0. The contacts of
        // the initial structure bond here unless no bond ever forms.
        let stats = sim.evaluate_forces(PairStep {
            history_dt: 0.0,
            strain_rate: 0.0,
            side: sim.state.side,
            bonds_form: sim.coefficients.bond_formation.bonds_initial_contacts(),
        });
        sim.state.last = sim.observe(&stats);
        sim.ledger = Ledger::starting(0, sim.held(), stats.virial[0] + stats.virial[3]);
        Ok(sim)
    }

    /// Coefficients, phase plan and checks derived from the parameters, around a state.
    fn assemble(params: &ValidParams, state: State) -> Result<Self, EngineError> {
        let coefficients = Coefficients::new(&params.model);
        let plan = PhasePlan::new(params, state.initial_side)?;
        let dt = params.protocol.dt_factor;
        let list_range = coefficients.cutoff + params.protocol.skin_d;
        Ok(Simulation {
            params: params.clone(),
            coefficients,
            dt,
            list_range,
            plan,
            state,
            search: NeighborSearch::default(),
            backend: Backend::detect(),
            ledger: Ledger::default(),
            sums: ParticleSums::default(),
        })
    }

    /// The job's parameters, as validated (with the derived dt in seconds,
    /// strain rate and identity).
    pub fn params(&self) -> &ValidParams {
        &self.params
    }

    pub fn coefficients(&self) -> &Coefficients {
        &self.coefficients
    }

    pub fn units(&self) -> &Units {
        self.params.units()
    }

    pub fn plan(&self) -> &PhasePlan {
        &self.plan
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// Time step in T.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    pub fn phase(&self) -> Phase {
        self.state.phase
    }

    pub fn is_done(&self) -> bool {
        self.state.phase == Phase::Done
    }

    /// Observables of the last step (reduced units).
    pub fn last_observables(&self) -> &StepObservables {
        &self.state.last
    }

    /// The energy account since the start of the job (reduced units).
    pub fn ledger(&self) -> &Ledger {
        &self.ledger
    }

    /// What the particles hold now.
    pub fn held(&self) -> Held {
        let st = &self.state;
        Held::of(
            &self.coefficients,
            &st.pairs,
            (&st.x, &st.y, st.side),
            (st.last.kinetic_energy, st.last.rotational_energy),
        )
    }

    /// Steps of [`CHUNK_PARTICLE_STEPS`] particle-steps for this job, at least `min`.
    pub fn chunk_steps(&self, min: u64) -> u64 {
        (CHUNK_PARTICLE_STEPS / self.state.x.len().max(1) as u64).max(min)
    }

    /// The steps at which this job records the snapshots of `request`.
    pub fn snapshot_points(&self, request: &SnapshotRequest) -> Vec<SnapshotPoint> {
        request.points(
            &self.plan,
            self.state.x.len(),
            self.dt * self.params.units().time_ns(),
        )
    }

    /// Current area fraction.
    pub fn density(&self) -> f64 {
        schedule::density_of(self.state.x.len(), self.state.side)
    }

    /// Advance up to `max_steps` steps, stopping early at the end of a phase.
    /// Samples completed on the way are appended to `samples`.
    pub fn run(
        &mut self,
        max_steps: u64,
        samples: &mut Vec<Sample>,
    ) -> Result<RunStatus, EngineError> {
        let mut steps = 0;
        let start_phase = self.state.phase;
        while steps < max_steps && self.state.phase == start_phase && start_phase != Phase::Done {
            self.step(samples)?;
            steps += 1;
        }
        Ok(RunStatus {
            steps,
            phase: self.state.phase,
            phase_ended: self.state.phase != start_phase,
        })
    }

    /// Run to the end of the protocol.
    pub fn run_to_end(&mut self, samples: &mut Vec<Sample>) -> Result<(), EngineError> {
        while !self.is_done() {
            self.run(u64::MAX, samples)?;
        }
        Ok(())
    }

    /// One velocity-Verlet step (MODEL.md §1, §3.3).
    ///
    /// Half kick with F(t); drift; affine rescale of the cell and positions when
    /// compressing; neighbour-list check; forces from the new positions and the
    /// half-step velocities (the usual DEM choice for velocity-dependent
    /// forces); second half kick; observables; sampling; instability checks.
    pub fn step(&mut self, samples: &mut Vec<Sample>) -> Result<(), EngineError> {
        let dt = self.dt;
        let half = 0.5 * dt;
        let (new_side, strain_rate) = match self.state.phase {
            Phase::Compression => {
                let n = self.state.phase_step;
                let c = &self.plan.compression;
                (c.side_after(n + 1), c.strain_rate(n, dt))
            }
            _ => (self.state.side, 0.0),
        };
        let kick = super::integrate::Kick {
            half,
            half_rot: half / INERTIA,
        };
        let st = &mut self.state;
        let ratio = new_side / st.side;
        let build_scale = new_side / st.build_side;
        let n = st.x.len();
        let max_disp2 = super::integrate::kick_drift(
            self.backend,
            super::integrate::Particles {
                x: &mut st.x,
                y: &mut st.y,
                vx: &mut st.vx,
                vy: &mut st.vy,
                angle: &mut st.angle,
                omega: &mut st.omega,
                fx: &st.fx,
                fy: &st.fy,
                torque: &st.torque,
            },
            kick,
            dt,
            ratio,
            &st.build_x,
            &st.build_y,
            build_scale,
        );
        st.side = new_side;
        // A pair outside the list at the build was farther than the list range;
        // it can now be inside the cutoff only if the shrink and the two
        // displacements close the gap.
        if build_scale * self.list_range - 2.0 * max_disp2.sqrt() < self.coefficients.cutoff {
            self.rebuild();
        }
        let stats = self.evaluate_forces(PairStep {
            history_dt: self.dt,
            strain_rate,
            side: self.state.side,
            bonds_form: self.coefficients.bond_formation.bonds_new_contacts(),
        });
        let st = &mut self.state;
        // Second half kick; the kinetic sums of `observe` are gathered on the way.
        let kinetic = super::integrate::kick_sum(
            self.backend,
            &mut st.vx,
            &mut st.vy,
            &mut st.omega,
            &st.fx,
            &st.fy,
            &st.torque,
            kick,
        );
        st.step += 1;
        st.phase_step += 1;
        let obs = super::integrate::observables(
            st.step as f64 * dt,
            st.side,
            n,
            INERTIA,
            &stats,
            &kinetic,
        );
        self.state.last = obs;
        self.state.block.add(&obs);
        self.ledger
            .book(ratio, stats.virial[0] + stats.virial[3], &stats.dissipation);
        self.check_stability(&stats, &obs)?;

        let st = &self.state;
        if self.plan.grid(st.phase).get(st.next_sample) == Some(&st.phase_step) {
            let held = self.held();
            self.check_ledger(&held)?;
            let ledger = self.ledger.sample(&held, self.params.units());
            let st = &mut self.state;
            let mut sample =
                st.block
                    .take(st.step, st.phase, st.phase_start_time, self.params.units());
            sample.ledger = ledger;
            samples.push(sample);
            st.next_sample += 1;
        }
        if self.state.phase_step >= self.plan.steps(self.state.phase) {
            self.advance_phase();
        }
        Ok(())
    }

    fn advance_phase(&mut self) {
        let st = &mut self.state;
        st.phase = match st.phase {
            Phase::PreRelax => Phase::Compression,
            Phase::Compression => Phase::PostRelax,
            Phase::PostRelax | Phase::Done => Phase::Done,
        };
        st.phase_step = 0;
        st.next_sample = 0;
        st.phase_start_time = st.step as f64 * self.dt;
        st.block = BlockAccumulator::default();
        self.skip_empty_phases();
    }

    fn skip_empty_phases(&mut self) {
        while self.state.phase != Phase::Done && self.plan.steps(self.state.phase) == 0 {
            self.advance_phase();
        }
    }

    fn rebuild(&mut self) {
        let st = &mut self.state;
        self.search.rebuild(
            &mut st.x,
            &mut st.y,
            st.side,
            self.list_range,
            self.coefficients.contact_cutoff + self.params.protocol.skin_d,
            &mut st.pairs,
        );
        st.build_x.clone_from(&st.x);
        st.build_y.clone_from(&st.y);
        st.build_side = st.side;
        st.rebuilds += 1;
    }

    /// Forces and torques of the current state, with the step's inputs
    /// (`step.history_dt`: how far the contact history advances).
    fn evaluate_forces(&mut self, step: PairStep) -> PairStats {
        let st = &mut self.state;
        forces::compute_on(
            self.backend,
            &self.coefficients,
            &step,
            &Kinematics {
                x: &st.x,
                y: &st.y,
                vx: &st.vx,
                vy: &st.vy,
                omega: &st.omega,
            },
            &mut st.pairs,
            &mut Loads {
                fx: &mut st.fx,
                fy: &mut st.fy,
                torque: &mut st.torque,
                sums: &mut self.sums,
            },
        )
    }

    fn observe(&self, stats: &PairStats) -> StepObservables {
        // `step` gathers the same sums in its second half kick.
        let st = &self.state;
        let kinetic = super::integrate::kinetic_sums(&st.vx, &st.vy, &st.omega);
        super::integrate::observables(
            st.step as f64 * self.dt,
            st.side,
            st.x.len(),
            INERTIA,
            stats,
            &kinetic,
        )
    }

    fn check_stability(&self, stats: &PairStats, obs: &StepObservables) -> Result<(), EngineError> {
        let st = &self.state;
        let limits = &self.params.protocol.limits;
        let energy = obs.kinetic_energy + obs.rotational_energy;
        let n = st.x.len();
        let instability =
            |quantity: &'static str, value: f64, limit: f64, particles: Vec<usize>| {
                Err(EngineError::Instability {
                    step: st.step,
                    phase: st.phase,
                    quantity,
                    value,
                    limit,
                    particles,
                })
            };
        if !energy.is_finite() || !obs.stress.iter().all(|v| v.is_finite()) {
            let bad: Vec<usize> = (0..n)
                .filter(|&k| {
                    ![
                        st.x[k],
                        st.y[k],
                        st.vx[k],
                        st.vy[k],
                        st.omega[k],
                        st.fx[k],
                        st.fy[k],
                        st.torque[k],
                    ]
                    .iter()
                    .all(|v| v.is_finite())
                })
                .take(8)
                .collect();
            return instability("non-finite state", f64::NAN, f64::NAN, bad);
        }
        // No law here means anything beyond a hundred times the modulus: a
        // stress above it is a blow-up the other limits were set too wide
        // to see, and it must not reach a sample.
        let stress = obs.stress.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if stress > ABSURD_STRESS {
            let pair = self.deepest_pair();
            return instability("contact stress |σ|/E", stress, ABSURD_STRESS, pair);
        }
        if stats.max_overlap > limits.max_overlap_d {
            let pair = self.deepest_pair();
            return instability("overlap h/d", stats.max_overlap, limits.max_overlap_d, pair);
        }
        if energy / n as f64 > limits.max_kinetic_energy {
            let fastest = (0..n)
                .max_by(|&a, &b| {
                    let ea = st.vx[a].powi(2) + st.vy[a].powi(2);
                    let eb = st.vx[b].powi(2) + st.vy[b].powi(2);
                    ea.total_cmp(&eb)
                })
                .unwrap_or(0);
            return instability(
                "kinetic energy per particle (E d^3)",
                energy / n as f64,
                limits.max_kinetic_energy,
                vec![fastest],
            );
        }
        Ok(())
    }

    /// The running guard of the energy books (issue 32): at every sample,
    /// before it is stored, the relative imbalance against
    /// `limits.max_ledger_imbalance`. Books that do not close mean the step
    /// does not resolve the dynamics (a stiff dashpot books a hundred times
    /// the work as "dissipated"): the job stops, and nothing it computed past
    /// the last sample that balanced is stored.
    fn check_ledger(&self, held: &Held) -> Result<(), EngineError> {
        let limit = self.params.protocol.limits.max_ledger_imbalance;
        let relative = self.ledger.relative_imbalance(held);
        if relative.abs() > limit {
            return Err(EngineError::Instability {
                step: self.state.step,
                phase: self.state.phase,
                quantity: "energy ledger imbalance (W - dE - D) over the largest of |W|, D and |E|",
                value: relative,
                limit,
                particles: Vec::new(),
            });
        }
        Ok(())
    }

    /// The pair with the largest overlap (for error reports).
    fn deepest_pair(&self) -> Vec<usize> {
        let st = &self.state;
        let p = &st.pairs;
        let mut best = (f64::NEG_INFINITY, 0, 0);
        for k in 0..p.len() {
            let (i, j) = (p.i[k] as usize, p.j[k] as usize);
            let dx = st.x[j] - st.x[i] + p.image_x[k] * st.side;
            let dy = st.y[j] - st.y[i] + p.image_y[k] * st.side;
            let h = 1.0 - (dx * dx + dy * dy).sqrt();
            if h > best.0 {
                best = (h, i, j);
            }
        }
        vec![best.1, best.2]
    }
}
