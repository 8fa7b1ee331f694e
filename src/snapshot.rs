//! Particle-level snapshots of a job's state, in SI at the boundary, and
//! their exports: a LAMMPS dump (custom, columns named), extended XYZ (which
//! OVITO reads with the cell) and CSV. Issue 17, first part: the state of
//! any job's last checkpoint (its final state once it is done). Each
//! snapshot also holds its contacts, with the forces of the engine's own
//! kernel ([`Simulation::pair_forces`]), and the per-particle quantities the
//! pictures colour by (`plot::packing`).
//!
//! Depends on `engine` only; writes to any `Write` (the CLI chooses files).

use std::io::Write;

use crate::engine::Simulation;

/// Moment of inertia of a sphere about a diameter over m d² (the engine's).
const INERTIA_OVER_MD2: f64 = 0.1;

/// One particle of a snapshot, SI (positions wrapped into the cell, with the
/// image counts of the unwrapped position).
#[derive(Clone, Debug, PartialEq)]
pub struct Particle {
    pub x_m: f64,
    pub y_m: f64,
    pub image_x: i64,
    pub image_y: i64,
    pub vx_m_s: f64,
    pub vy_m_s: f64,
    pub omega_rad_s: f64,
    /// Total force of the last evaluation (pairs and attraction).
    pub fx_n: f64,
    pub fy_n: f64,
}

/// One contact of a snapshot: a pair that touches (h > 0) or is bonded (a
/// bonded pair may be in tension, apart), with its forces at the last
/// evaluation of the step, SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Particle indices into [`Snapshot::particles`], i < j.
    pub i: usize,
    pub j: usize,
    /// The image of j that i interacts with, in cell sides, in the
    /// snapshot's wrapped coordinates: its centre is at
    /// (x_j + shift_x L, y_j + shift_y L), so the line i → j is the segment
    /// from i to that point (it leaves the cell where the pair straddles it).
    pub shift_x: i64,
    pub shift_y: i64,
    /// Normal force f_n along n (the unit vector from i to j), positive when
    /// repulsive: Hertz and its dashpot, minus a bond's tension, minus the
    /// Hamaker attraction. The force on j is f_n n − f_t t, t = (−n_y, n_x);
    /// the opposite acts on i.
    pub normal_n: f64,
    /// Tangential force f_t (the engine's sign, as above).
    pub tangential_n: f64,
    /// Overlap h = d − r, m (negative: the gap of a bonded pair in tension).
    pub overlap_m: f64,
    pub bonded: bool,
}

/// The state of a job at one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub job_id: String,
    pub step: u64,
    /// The phase at this step (`done` once the protocol has ended).
    pub phase: String,
    /// Time since the start of the job.
    pub time_s: f64,
    /// Side of the periodic square cell.
    pub side_m: f64,
    pub diameter_m: f64,
    pub mass_kg: f64,
    pub particles: Vec<Particle>,
    /// Touching and bonded pairs, in the pair list's order.
    pub contacts: Vec<Contact>,
}

impl Snapshot {
    /// The snapshot of a simulation's current state.
    pub fn of(sim: &Simulation, job_id: &str) -> Snapshot {
        let st = sim.state();
        let u = sim.units();
        let (l, t, f) = (u.length_m, u.time_s, u.force_n());
        let side = st.side;
        let particles = (0..st.x.len())
            .map(|k| {
                let (ix, iy) = ((st.x[k] / side).floor(), (st.y[k] / side).floor());
                Particle {
                    x_m: (st.x[k] - ix * side) * l,
                    y_m: (st.y[k] - iy * side) * l,
                    image_x: ix as i64,
                    image_y: iy as i64,
                    vx_m_s: st.vx[k] * l / t,
                    vy_m_s: st.vy[k] * l / t,
                    omega_rad_s: st.omega[k] / t,
                    fx_n: st.fx[k] * f,
                    fy_n: st.fy[k] * f,
                }
            })
            .collect::<Vec<Particle>>();
        let contacts = sim
            .pair_forces()
            .into_iter()
            .filter(|p| p.contact)
            .map(|p| {
                let image = |k: usize| (particles[k].image_x, particles[k].image_y);
                let ((ix, iy), (jx, jy)) = (image(p.i), image(p.j));
                Contact {
                    i: p.i,
                    j: p.j,
                    shift_x: p.image_x as i64 + jx - ix,
                    shift_y: p.image_y as i64 + jy - iy,
                    normal_n: p.normal * f,
                    tangential_n: p.tangential * f,
                    overlap_m: p.overlap * l,
                    bonded: p.bonded,
                }
            })
            .collect();
        Snapshot {
            job_id: job_id.to_string(),
            step: st.step,
            phase: if sim.is_done() {
                "done".into()
            } else {
                sim.phase().name().into()
            },
            time_s: st.step as f64 * sim.dt() * t,
            side_m: side * l,
            diameter_m: l,
            mass_kg: u.mass_kg,
            particles,
            contacts,
        }
    }

    /// Area fraction of the disks in the cell.
    pub fn density(&self) -> f64 {
        let d = self.diameter_m;
        self.particles.len() as f64 * std::f64::consts::FRAC_PI_4 * d * d
            / (self.side_m * self.side_m)
    }

    /// Contacts of each particle (touching or bonded pairs): the coordination number.
    pub fn coordination(&self) -> Vec<u32> {
        let mut z = vec![0; self.particles.len()];
        for c in &self.contacts {
            z[c.i] += 1;
            z[c.j] += 1;
        }
        z
    }

    /// Speed |v| of each particle, m/s.
    pub fn speed_m_s(&self) -> Vec<f64> {
        self.particles
            .iter()
            .map(|p| p.vx_m_s.hypot(p.vy_m_s))
            .collect()
    }

    /// Pressure of each particle from its contacts, Pa (positive: compressed):
    /// half of each contact's virial r f_n goes to each of its particles,
    /// p_i = (1/(4 d A_i)) Σ_c r_c f_n,c with r_c = d − h_c the centre
    /// distance and A_i = π d²/4 the disk's area, over a slab of thickness d
    /// like the engine's stress (MODEL.md §4). So Σ_i p_i A_i / L² is the
    /// contacts' share of the sample's pressure (the attraction between
    /// pairs that do not touch is left out).
    pub fn pressure_pa(&self) -> Vec<f64> {
        let d = self.diameter_m;
        let per_virial = 1.0 / (std::f64::consts::PI * d * d * d);
        let mut p = vec![0.0; self.particles.len()];
        for c in &self.contacts {
            let w = (d - c.overlap_m) * c.normal_n * per_virial;
            p[c.i] += w;
            p[c.j] += w;
        }
        p
    }

    /// The contacts as CSV, one row per contact, units in the column names;
    /// i and j are the particles' ids of [`Snapshot::write_csv`] (from 1).
    pub fn write_contacts_csv(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let nm = 1e9;
        writeln!(
            w,
            "i,j,shift_x,shift_y,normal_nn,tangential_nn,overlap_nm,bonded"
        )?;
        for c in &self.contacts {
            writeln!(
                w,
                "{},{},{},{},{:e},{:e},{:e},{}",
                c.i + 1,
                c.j + 1,
                c.shift_x,
                c.shift_y,
                c.normal_n * nm,
                c.tangential_n * nm,
                c.overlap_m * nm,
                u8::from(c.bonded)
            )?;
        }
        Ok(())
    }

    /// Translational and rotational kinetic energy, J.
    pub fn kinetic_energy_j(&self) -> f64 {
        let inertia = INERTIA_OVER_MD2 * self.mass_kg * self.diameter_m * self.diameter_m;
        self.particles
            .iter()
            .map(|p| {
                0.5 * self.mass_kg * (p.vx_m_s * p.vx_m_s + p.vy_m_s * p.vy_m_s)
                    + 0.5 * inertia * p.omega_rad_s * p.omega_rad_s
            })
            .sum()
    }

    /// A LAMMPS dump (`dump custom`), SI units (`units si`), z = 0, the cell
    /// periodic in x and y (a slab of one diameter in z).
    pub fn write_lammps_dump(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let d = self.diameter_m;
        writeln!(w, "ITEM: TIMESTEP")?;
        writeln!(w, "{}", self.step)?;
        writeln!(w, "ITEM: NUMBER OF ATOMS")?;
        writeln!(w, "{}", self.particles.len())?;
        writeln!(w, "ITEM: BOX BOUNDS pp pp ff")?;
        writeln!(w, "0 {:e}", self.side_m)?;
        writeln!(w, "0 {:e}", self.side_m)?;
        writeln!(w, "{:e} {:e}", -0.5 * d, 0.5 * d)?;
        writeln!(
            w,
            "ITEM: ATOMS id type radius mass x y z ix iy iz vx vy vz omegax omegay omegaz fx fy fz"
        )?;
        for (k, p) in self.particles.iter().enumerate() {
            writeln!(
                w,
                "{} 1 {:e} {:e} {:e} {:e} 0 {} {} 0 {:e} {:e} 0 0 0 {:e} {:e} {:e} 0",
                k + 1,
                0.5 * d,
                self.mass_kg,
                p.x_m,
                p.y_m,
                p.image_x,
                p.image_y,
                p.vx_m_s,
                p.vy_m_s,
                p.omega_rad_s,
                p.fx_n,
                p.fy_n
            )?;
        }
        Ok(())
    }

    /// Extended XYZ: the cell in `Lattice` (nm), periodic in x and y; per
    /// particle species, position (nm), velocity (m/s), angular velocity
    /// (rad/s), force (nN), radius (nm).
    pub fn write_extended_xyz(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let nm = 1e9;
        let (side, d) = (self.side_m * nm, self.diameter_m * nm);
        writeln!(w, "{}", self.particles.len())?;
        writeln!(
            w,
            "Lattice=\"{side:e} 0 0 0 {side:e} 0 0 0 {d:e}\" Properties=species:S:1:pos:R:3:velo:R:3:omega:R:1:force:R:3:radius:R:1 \
             pbc=\"T T F\" Time={:e} step={} phase={} job={} units=\"pos nm, velo m/s, omega rad/s, force nN, radius nm, Time s\"",
            self.time_s, self.step, self.phase, self.job_id
        )?;
        for p in &self.particles {
            writeln!(
                w,
                "Al2O3 {:e} {:e} 0 {:e} {:e} 0 {:e} {:e} {:e} 0 {:e}",
                p.x_m * nm,
                p.y_m * nm,
                p.vx_m_s,
                p.vy_m_s,
                p.omega_rad_s,
                p.fx_n * nm,
                p.fy_n * nm,
                0.5 * d
            )?;
        }
        Ok(())
    }

    /// CSV, one row per particle, units in the column names.
    pub fn write_csv(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let nm = 1e9;
        writeln!(
            w,
            "id,x_nm,y_nm,image_x,image_y,vx_m_s,vy_m_s,omega_rad_s,fx_nn,fy_nn"
        )?;
        for (k, p) in self.particles.iter().enumerate() {
            writeln!(
                w,
                "{},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{:e}",
                k + 1,
                p.x_m * nm,
                p.y_m * nm,
                p.image_x,
                p.image_y,
                p.vx_m_s,
                p.vy_m_s,
                p.omega_rad_s,
                p.fx_n * nm,
                p.fy_n * nm
            )?;
        }
        Ok(())
    }
}
