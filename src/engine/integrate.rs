//! The O(N) loops of one velocity-Verlet step (MODEL.md §1, §3.3) over the
//! particle arrays, and the per-step observables built from their sums.
//!
//! The loops run eight particles at a time on the kernel's [`Lanes`]
//! (AVX-512, AVX2 or NEON where the kernel runs on them, the portable lanes
//! otherwise: the same operations, so the same bits). The reductions (the largest displacement,
//! the kinetic sums) ride along in the same pass, one accumulator per lane,
//! so each loop reads and writes every array once.

use super::forces::PairStats;
#[cfg(target_arch = "aarch64")]
use super::lanes::Neon;
use super::lanes::{sum8, Backend, Lanes, Portable, WIDTH};
#[cfg(target_arch = "x86_64")]
use super::lanes::{Avx2, Avx512};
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
/// `build_scale` (the neighbour-list criterion). On the lanes of `backend`:
/// the same operations per particle and the same reductions on every one,
/// so the same bits.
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
    let args = (p, kick, dt, ratio, build_x, build_y, build_scale);
    match backend {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: a simulation's backend is one its CPU supports.
        Backend::Avx512 => unsafe { kick_drift_avx512(args) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Backend::Avx2 => unsafe { kick_drift_avx2(args) },
        #[cfg(target_arch = "aarch64")]
        // SAFETY: NEON is part of the aarch64 baseline.
        Backend::Neon => unsafe { kick_drift_tuple::<Neon>(args) },
        // SAFETY: the portable lanes need no CPU feature.
        _ => unsafe { kick_drift_tuple::<Portable>(args) },
    }
}

/// [`kick_drift`]'s arguments.
type KickDriftArgs<'a> = (Particles<'a>, Kick, f64, f64, &'a [f64], &'a [f64], f64);

#[inline(always)]
unsafe fn kick_drift_tuple<L: Lanes>((p, kick, dt, ratio, bx, by, scale): KickDriftArgs) -> f64 {
    unsafe { kick_drift_body::<L>(p, kick, dt, ratio, bx, by, scale) }
}

/// The instances of the integrator's loops compiled with a backend's CPU
/// features (x86-64 only).
macro_rules! integrator_with {
    ($drift:ident, $sum:ident, $lanes:ty, $features:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        unsafe fn $drift(args: KickDriftArgs) -> f64 {
            unsafe { kick_drift_tuple::<$lanes>(args) }
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        unsafe fn $sum(args: KickSumArgs) -> KineticSums {
            unsafe { kick_sum_tuple::<$lanes>(args) }
        }
    };
}

integrator_with!(
    kick_drift_avx512,
    kick_sum_avx512,
    Avx512,
    "avx512f,avx512vl,avx512bw,avx512dq"
);
integrator_with!(kick_drift_avx2, kick_sum_avx2, Avx2, "avx2,fma,popcnt");

/// One pass over the particles, eight at a time: the kick, the drift and
/// the displacement since the build, reduced by `max` per lane (exact, so
/// the grouping does not matter); the N mod 8 last ones one by one.
#[inline(always)]
unsafe fn kick_drift_body<L: Lanes>(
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
    let whole = n - n % WIDTH;
    let mut largest = 0.0;
    unsafe {
        let s = |v: f64| L::splat(v);
        let (half, half_rot, dt_l, ratio_l, scale) = (
            s(kick.half),
            s(kick.half_rot),
            s(dt),
            s(ratio),
            s(build_scale),
        );
        let mut lane = s(0.0);
        for k in (0..whole).step_by(WIDTH) {
            let u = L::add(
                L::load(vx.as_ptr().add(k)),
                L::mul(half, L::load(fx.as_ptr().add(k))),
            );
            let v = L::add(
                L::load(vy.as_ptr().add(k)),
                L::mul(half, L::load(fy.as_ptr().add(k))),
            );
            let w = L::add(
                L::load(omega.as_ptr().add(k)),
                L::mul(half_rot, L::load(torque.as_ptr().add(k))),
            );
            L::store(vx.as_mut_ptr().add(k), u);
            L::store(vy.as_mut_ptr().add(k), v);
            L::store(omega.as_mut_ptr().add(k), w);
            let xk = L::mul(L::add(L::load(x.as_ptr().add(k)), L::mul(dt_l, u)), ratio_l);
            let yk = L::mul(L::add(L::load(y.as_ptr().add(k)), L::mul(dt_l, v)), ratio_l);
            L::store(x.as_mut_ptr().add(k), xk);
            L::store(y.as_mut_ptr().add(k), yk);
            let a = angle.as_mut_ptr().add(k);
            L::store(a, L::add(L::load(a), L::mul(dt_l, w)));
            let ddx = L::sub(xk, L::mul(scale, L::load(bx.as_ptr().add(k))));
            let ddy = L::sub(yk, L::mul(scale, L::load(by.as_ptr().add(k))));
            lane = L::max(L::add(L::mul(ddx, ddx), L::mul(ddy, ddy)), lane);
        }
        for d in L::to_array(lane) {
            largest = larger(largest, d);
        }
    }
    for k in whole..n {
        let u = vx[k] + kick.half * fx[k];
        let v = vy[k] + kick.half * fy[k];
        let w = omega[k] + kick.half_rot * torque[k];
        vx[k] = u;
        vy[k] = v;
        omega[k] = w;
        x[k] = (x[k] + dt * u) * ratio;
        y[k] = (y[k] + dt * v) * ratio;
        angle[k] += dt * w;
        let ddx = x[k] - build_scale * bx[k];
        let ddy = y[k] - build_scale * by[k];
        largest = larger(largest, ddx * ddx + ddy * ddy);
    }
    largest
}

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
/// ([`kinetic_sums`], so the two agree bit for bit). On the lanes of
/// `backend`, with the same bits on every one.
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
    let args = (vx, vy, omega, fx, fy, torque, kick);
    match backend {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: a simulation's backend is one its CPU supports.
        Backend::Avx512 => unsafe { kick_sum_avx512(args) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Backend::Avx2 => unsafe { kick_sum_avx2(args) },
        #[cfg(target_arch = "aarch64")]
        // SAFETY: NEON is part of the aarch64 baseline.
        Backend::Neon => unsafe { kick_sum_tuple::<Neon>(args) },
        // SAFETY: the portable lanes need no CPU feature.
        _ => unsafe { kick_sum_tuple::<Portable>(args) },
    }
}

/// [`kick_sum`]'s arguments.
type KickSumArgs<'a> = (
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a [f64],
    &'a [f64],
    &'a [f64],
    Kick,
);

#[inline(always)]
unsafe fn kick_sum_tuple<L: Lanes>(
    (vx, vy, omega, fx, fy, torque, kick): KickSumArgs,
) -> KineticSums {
    unsafe { kick_sum_body::<L>(vx, vy, omega, fx, fy, torque, kick) }
}

/// The kinetic sums of the current velocities: the same sums as
/// [`kick_sum`], in the same order (particle k in partial sum k mod 8 for
/// the whole chunks of eight, the N mod 8 last ones in sum 0).
pub fn kinetic_sums(vx: &[f64], vy: &[f64], omega: &[f64]) -> KineticSums {
    let n = vx.len();
    let (vx, vy, omega) = (&vx[..n], &vy[..n], &omega[..n]);
    let whole = n - n % WIDTH;
    let (mut u2, mut uv, mut v2, mut w2) = ([0.0; WIDTH], [0.0; WIDTH], [0.0; WIDTH], [0.0; WIDTH]);
    for k in 0..n {
        let l = if k < whole { k % WIDTH } else { 0 };
        let (u, v, w) = (vx[k], vy[k], omega[k]);
        u2[l] += u * u;
        uv[l] += u * v;
        v2[l] += v * v;
        w2[l] += w * w;
    }
    KineticSums {
        translation: [sum8(u2), sum8(uv), sum8(v2)],
        rotation: sum8(w2),
    }
}

/// The second half kick and the kinetic sums in one pass, eight
/// particles at a time: lane l sums the particles k ≡ l (mod 8) of the whole
/// chunks, lane 0 then the N mod 8 last ones, and the lanes are added in
/// [`sum8`]'s fixed order.
#[inline(always)]
unsafe fn kick_sum_body<L: Lanes>(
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
    let whole = n - n % WIDTH;
    let (mut u2, mut uv, mut v2, mut w2);
    unsafe {
        let zero = L::splat(0.0);
        let (mut su2, mut suv, mut sv2, mut sw2) = (zero, zero, zero, zero);
        let (fx, fy, torque) = (&fx[..n], &fy[..n], &torque[..n]);
        let (half, half_rot) = (L::splat(kick.half), L::splat(kick.half_rot));
        for k in (0..whole).step_by(WIDTH) {
            let (pu, pv, pw) = (
                vx.as_mut_ptr().add(k),
                vy.as_mut_ptr().add(k),
                omega.as_mut_ptr().add(k),
            );
            let u = L::add(L::load(pu), L::mul(half, L::load(fx.as_ptr().add(k))));
            let v = L::add(L::load(pv), L::mul(half, L::load(fy.as_ptr().add(k))));
            let w = L::add(
                L::load(pw),
                L::mul(half_rot, L::load(torque.as_ptr().add(k))),
            );
            L::store(pu, u);
            L::store(pv, v);
            L::store(pw, w);
            su2 = L::add(su2, L::mul(u, u));
            suv = L::add(suv, L::mul(u, v));
            sv2 = L::add(sv2, L::mul(v, v));
            sw2 = L::add(sw2, L::mul(w, w));
        }
        (u2, uv, v2, w2) = (
            L::to_array(su2),
            L::to_array(suv),
            L::to_array(sv2),
            L::to_array(sw2),
        );
        for k in whole..n {
            vx[k] += kick.half * fx[k];
            vy[k] += kick.half * fy[k];
            omega[k] += kick.half_rot * torque[k];
            let (u, v, w) = (vx[k], vy[k], omega[k]);
            u2[0] += u * u;
            uv[0] += u * v;
            v2[0] += v * v;
            w2[0] += w * w;
        }
    }
    KineticSums {
        translation: [sum8(u2), sum8(uv), sum8(v2)],
        rotation: sum8(w2),
    }
}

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
        sliding: stats.sliding as f64,
        kinetic_energy: 0.5 * (t[0] + t[2]),
        rotational_energy: 0.5 * inertia * kinetic.rotation,
        max_overlap: stats.max_overlap,
    }
}
