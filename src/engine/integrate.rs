//! The O(N) loops of one velocity-Verlet step (MODEL.md §1, §3.3) over the
//! particle arrays, and the per-step observables built from their sums.
//!
//! The loops take slices cut to the particle count, so that the bounds checks
//! hoist out of them. The reductions (the largest displacement, the kinetic
//! sums) run in a pass of their own with several independent accumulators, so
//! that the update loops carry no serial dependency and vectorise.

use super::forces::PairStats;
use super::lanes::{sum8, Backend};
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
/// `build_scale` (the neighbour-list criterion). On AVX-512 when `backend`
/// says so: the same operations per particle and the same reductions, so the
/// same bits.
#[allow(clippy::too_many_arguments)]
pub fn kick_drift(
    backend: Backend,
    p: Particles,
    kick: Kick,
    dt: f64,
    ratio: f64,
    build_x: &[f64],
    build_y: &[f64],
    build_scale: f64,
) -> f64 {
    match backend {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the backend is only ever Avx512 on a CPU that has it.
        Backend::Avx512 => unsafe {
            kick_drift_avx512(p, kick, dt, ratio, build_x, build_y, build_scale)
        },
        _ => kick_drift_body(p, kick, dt, ratio, build_x, build_y, build_scale),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
unsafe fn kick_drift_avx512(
    p: Particles,
    kick: Kick,
    dt: f64,
    ratio: f64,
    build_x: &[f64],
    build_y: &[f64],
    build_scale: f64,
) -> f64 {
    kick_drift_body(p, kick, dt, ratio, build_x, build_y, build_scale)
}

#[inline(always)]
fn kick_drift_body(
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
    for k in 0..n {
        let u = vx[k] + kick.half * fx[k];
        let v = vy[k] + kick.half * fy[k];
        let w = omega[k] + kick.half_rot * torque[k];
        vx[k] = u;
        vy[k] = v;
        omega[k] = w;
        x[k] = (x[k] + dt * u) * ratio;
        y[k] = (y[k] + dt * v) * ratio;
        angle[k] += dt * w;
    }
    // The largest displacement, in LANES running maxima (particle k in lane
    // k mod LANES) so that the loop carries no serial dependency; the maximum
    // of a set does not depend on the order in which it is taken.
    let mut lane = [0.0f64; LANES];
    let chunks = x
        .chunks_exact(LANES)
        .zip(y.chunks_exact(LANES))
        .zip(bx.chunks_exact(LANES).zip(by.chunks_exact(LANES)));
    for ((cx, cy), (cbx, cby)) in chunks {
        for l in 0..LANES {
            let ddx = cx[l] - build_scale * cbx[l];
            let ddy = cy[l] - build_scale * cby[l];
            lane[l] = larger(lane[l], ddx * ddx + ddy * ddy);
        }
    }
    for k in n - n % LANES..n {
        let ddx = x[k] - build_scale * bx[k];
        let ddy = y[k] - build_scale * by[k];
        lane[0] = larger(lane[0], ddx * ddx + ddy * ddy);
    }
    lane.iter().fold(0.0, |m, &d| larger(m, d))
}

/// Independent running maxima of the displacement criterion.
const LANES: usize = 4;

/// max(m, d) for a running maximum m that is never NaN: a NaN d is ignored,
/// as by `f64::max`, but in one instruction on the loop-carried path.
#[inline(always)]
fn larger(m: f64, d: f64) -> f64 {
    if d > m {
        d
    } else {
        m
    }
}

/// Σ v_x², Σ v_x v_y, Σ v_y² and Σ ω² (m = 1), each summed in eight partial
/// sums (particle k in sum k mod 8), then the eight added in a fixed order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KineticSums {
    pub translation: [f64; 3],
    pub rotation: f64,
}

/// Second half kick; returns the kinetic sums of the new velocities
/// ([`kinetic_sums`], so the two agree bit for bit). On AVX-512 when
/// `backend` says so, with the same bits.
#[allow(clippy::too_many_arguments)]
pub fn kick_sum(
    backend: Backend,
    vx: &mut [f64],
    vy: &mut [f64],
    omega: &mut [f64],
    fx: &[f64],
    fy: &[f64],
    torque: &[f64],
    kick: Kick,
) -> KineticSums {
    match backend {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the backend is only ever Avx512 on a CPU that has it.
        Backend::Avx512 => unsafe { kick_sum_avx512(vx, vy, omega, fx, fy, torque, kick) },
        _ => kick_sum_body(vx, vy, omega, fx, fy, torque, kick),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
unsafe fn kick_sum_avx512(
    vx: &mut [f64],
    vy: &mut [f64],
    omega: &mut [f64],
    fx: &[f64],
    fy: &[f64],
    torque: &[f64],
    kick: Kick,
) -> KineticSums {
    kick_sum_body(vx, vy, omega, fx, fy, torque, kick)
}

#[inline(always)]
fn kick_sum_body(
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
    for k in 0..n {
        vx[k] += kick.half * fx[k];
        vy[k] += kick.half * fy[k];
        omega[k] += kick.half_rot * torque[k];
    }
    kinetic_body(vx, vy, omega)
}

/// The kinetic sums of the current velocities (the same sums as [`kick_sum`]).
pub fn kinetic_sums(vx: &[f64], vy: &[f64], omega: &[f64]) -> KineticSums {
    kinetic_body(vx, vy, omega)
}

#[inline(always)]
fn kinetic_body(vx: &[f64], vy: &[f64], omega: &[f64]) -> KineticSums {
    let n = vx.len();
    let (vx, vy, omega) = (&vx[..n], &vy[..n], &omega[..n]);
    // Eight partial sums (particle k in sum k mod 8, the last n mod 8
    // particles in sum 0), added in a fixed tree at the end: an eighth of the
    // loop-carried dependency of one running sum, and eight lanes to vectorise.
    let mut u2 = [0.0f64; 8];
    let mut uv = [0.0f64; 8];
    let mut v2 = [0.0f64; 8];
    let mut w2 = [0.0f64; 8];
    let chunks = vx
        .chunks_exact(8)
        .zip(vy.chunks_exact(8))
        .zip(omega.chunks_exact(8));
    for ((cu, cv), cw) in chunks {
        for l in 0..8 {
            u2[l] += cu[l] * cu[l];
            uv[l] += cu[l] * cv[l];
            v2[l] += cv[l] * cv[l];
            w2[l] += cw[l] * cw[l];
        }
    }
    for k in n - n % 8..n {
        let (u, v, w) = (vx[k], vy[k], omega[k]);
        u2[0] += u * u;
        uv[0] += u * v;
        v2[0] += v * v;
        w2[0] += w * w;
    }
    KineticSums {
        translation: [sum8(u2), sum8(uv), sum8(v2)],
        rotation: sum8(w2),
    }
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
