//! The O(N) loops of one velocity-Verlet step (MODEL.md §1, §3.3) over the
//! particle arrays, and the per-step observables built from their sums.
//!
//! The loops take slices cut to the particle count, so that the bounds checks
//! hoist out of them; the kinetic sums of the observables are gathered in the
//! second half kick instead of in a separate pass.

use super::forces::PairStats;
use super::observe::StepObservables;
use super::schedule;

/// The particle arrays a step updates (all of length N).
pub struct Particles<'a> {
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub vx: &'a mut [f64],
    pub vy: &'a mut [f64],
    pub angle: &'a mut [f64],
    pub omega: &'a mut [f64],
    pub fx: &'a [f64],
    pub fy: &'a [f64],
    pub torque: &'a [f64],
}

/// Coefficients of a half kick: v += `half` F, ω += `half_rot` τ
/// (`half_rot` = dt/(2J)).
#[derive(Clone, Copy, Debug)]
pub struct Kick {
    pub half: f64,
    pub half_rot: f64,
}

/// First half kick, drift by `dt` and affine rescale by `ratio`; returns the
/// largest squared displacement from the build positions scaled by
/// `build_scale` (the neighbour-list criterion).
pub fn kick_drift(
    p: Particles,
    kick: Kick,
    dt: f64,
    ratio: f64,
    build_x: &[f64],
    build_y: &[f64],
    build_scale: f64,
) -> f64 {
    let n = p.x.len();
    let (x, y) = (&mut p.x[..n], &mut p.y[..n]);
    let (vx, vy) = (&mut p.vx[..n], &mut p.vy[..n]);
    let (angle, omega) = (&mut p.angle[..n], &mut p.omega[..n]);
    let (fx, fy, torque) = (&p.fx[..n], &p.fy[..n], &p.torque[..n]);
    let (bx, by) = (&build_x[..n], &build_y[..n]);
    let mut max_disp2 = 0.0f64;
    for k in 0..n {
        let u = vx[k] + kick.half * fx[k];
        let v = vy[k] + kick.half * fy[k];
        let w = omega[k] + kick.half_rot * torque[k];
        vx[k] = u;
        vy[k] = v;
        omega[k] = w;
        let xk = (x[k] + dt * u) * ratio;
        let yk = (y[k] + dt * v) * ratio;
        x[k] = xk;
        y[k] = yk;
        angle[k] += dt * w;
        let ddx = xk - build_scale * bx[k];
        let ddy = yk - build_scale * by[k];
        max_disp2 = max_disp2.max(ddx * ddx + ddy * ddy);
    }
    max_disp2
}

/// Σ v_x², Σ v_x v_y, Σ v_y² and Σ ω² (m = 1), summed in particle order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KineticSums {
    pub translation: [f64; 3],
    pub rotation: f64,
}

/// Second half kick; returns the kinetic sums of the new velocities.
pub fn kick_sum(
    vx: &mut [f64],
    vy: &mut [f64],
    omega: &mut [f64],
    fx: &[f64],
    fy: &[f64],
    torque: &[f64],
    kick: Kick,
) -> KineticSums {
    let n = vx.len();
    let (vx, vy, omega) = (&mut vx[..n], &mut vy[..n], &mut omega[..n]);
    let (fx, fy, torque) = (&fx[..n], &fy[..n], &torque[..n]);
    let mut s = KineticSums::default();
    for k in 0..n {
        let u = vx[k] + kick.half * fx[k];
        let v = vy[k] + kick.half * fy[k];
        let w = omega[k] + kick.half_rot * torque[k];
        vx[k] = u;
        vy[k] = v;
        omega[k] = w;
        s.translation[0] += u * u;
        s.translation[1] += u * v;
        s.translation[2] += v * v;
        s.rotation += w * w;
    }
    s
}

/// The kinetic sums of the current velocities (the same sums as [`kick_sum`]).
pub fn kinetic_sums(vx: &[f64], vy: &[f64], omega: &[f64]) -> KineticSums {
    let n = vx.len();
    let (vx, vy, omega) = (&vx[..n], &vy[..n], &omega[..n]);
    let mut s = KineticSums::default();
    for k in 0..n {
        s.translation[0] += vx[k] * vx[k];
        s.translation[1] += vx[k] * vy[k];
        s.translation[2] += vy[k] * vy[k];
        s.rotation += omega[k] * omega[k];
    }
    s
}

/// One step's observables (MODEL.md §4) of `n` particles with moment of
/// inertia `inertia` in a cell of side `side` at time `time`.
pub fn observables(
    time: f64,
    side: f64,
    n: usize,
    inertia: f64,
    stats: &PairStats,
    kinetic: &KineticSums,
) -> StepObservables {
    // 2D cell of thickness d: volume L² (d = 1).
    let inv_volume = 1.0 / (side * side);
    let t = &kinetic.translation;
    StepObservables {
        time,
        density: schedule::density_of(n, side),
        side,
        stress: stats.virial.map(|v| v * inv_volume),
        kinetic_stress: t.map(|v| v * inv_volume),
        coordination: 2.0 * stats.contacts as f64 / n as f64,
        bonds: stats.bonds as f64,
        kinetic_energy: 0.5 * (t[0] + t[2]),
        rotational_energy: 0.5 * inertia * kinetic.rotation,
        max_overlap: stats.max_overlap,
    }
}
