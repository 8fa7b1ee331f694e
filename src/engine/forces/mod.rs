//! The pair-force kernel: every law of MODEL.md §2 over the Verlet list, the
//! virial stress, the contact statistics and the energy the dissipative laws
//! take in one step.
//!
//! The kernel is generic over five `const bool`s, one per law, and
//! [`compute`] dispatches once per step to the instance for the scene's laws:
//! a law that is off is compiled out, not skipped by a branch per pair. It is
//! also generic over the [`Lanes`] that run it: eight pairs at a time, on
//! AVX-512 where the CPU has it, with the same bits on the portable lanes.
//!
//! Every pair is evaluated branch-free, its laws selected by masks (touching,
//! bonded, sliding, in range). Where things are:
//!
//! - `pipeline.rs`: the walk over the list, a software pipeline over chunks
//!   of eight pairs (the geometry of the next chunk, the divider's work, is
//!   issued before the laws of this one), the far pairs (attraction only),
//!   and the sum of the pair forces into the particles in list order, as
//!   32-byte records, so that the sum order, and hence every bit of the
//!   result, does not depend on the lanes;
//! - `coefficients.rs`: the coefficients of a step, one per lane, and the
//!   kernel's running totals;
//! - `geometry.rs`: separation, distance, overlap, the Hamaker attraction;
//! - `laws.rs`: one chunk's laws in the order of `contact/mod.rs`, calling
//!   `normal.rs` (Hertz, its viscous partner, bond tension, attraction),
//!   `tangential.rs` (linearised Mindlin with the Coulomb cut) and `bond.rs`
//!   (flexural moment and breakage).

mod bond;
mod coefficients;
mod geometry;
mod laws;
mod normal;
mod pipeline;
mod tangential;

use super::contact::Coefficients;
use super::lanes::{self, Backend, Portable};
use super::neighbor::PairList;

pub use pipeline::ParticleSums;

/// Read-only per-particle inputs of the kernel.
pub struct Kinematics<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub vx: &'a [f64],
    pub vy: &'a [f64],
    pub omega: &'a [f64],
}

/// Per-particle outputs of the kernel (overwritten, not accumulated), and the
/// buffer the pair forces are summed in (kept by the caller between steps, so
/// that a step allocates nothing).
pub struct Loads<'a> {
    pub fx: &'a mut [f64],
    pub fy: &'a mut [f64],
    pub torque: &'a mut [f64],
    pub sums: &'a mut ParticleSums,
}

/// The energy the dissipative laws took in one step (units of E d³). The
/// dashpots' is zero when the history does not advance (dt = 0); the slip and
/// the breakage are what the Coulomb cut and the breaks of this evaluation
/// took, which a stored history beyond the limits gives even then.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dissipation {
    /// Every dashpot: the normal partner of Hertz and of the bond tension,
    /// the tangential one, the bond's rotational one (force × rate × dt).
    pub viscous: f64,
    /// Coulomb slip: the limit force times the slip of the step.
    pub slip: f64,
    /// Bond breaking: the elastic energy a bond held when it broke (tension,
    /// flexure, and the tangential spring's share of the neck).
    pub breakage: f64,
}

/// What one evaluation of all pair forces measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairStats {
    /// Σ_pairs F_a r_b over all pairs: [xx, xy, yx, yy] (units of E d³).
    pub virial: [f64; 4],
    /// Pairs that carry a contact force (h > 0 or bonded), N_c.
    pub contacts: u32,
    /// Bonded pairs after this step.
    pub bonds: u32,
    /// Contacts at the Coulomb limit this step (sliding; never a bonded pair).
    pub sliding: u32,
    /// Largest overlap h/d (0 when nothing touches).
    pub max_overlap: f64,
    /// What the dissipative laws took over `history_dt`.
    pub dissipation: Dissipation,
}

/// What one force evaluation needs besides the state: the time the contact
/// history advances, the imposed strain rate, the cell side, and whether
/// new bonds may form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairStep {
    /// Time by which the history (ξ, bond state, θ_r) advances, units of T
    /// (0 for the forces of a state, with no time passing).
    pub history_dt: f64,
    /// Linear rate of the imposed affine compression, −d ln L/dt in 1/T (0 at
    /// fixed cell): it enters the normal approach rate ḣ.
    pub strain_rate: f64,
    /// Cell side, units of d.
    pub side: f64,
    /// Whether an unbonded pair that touches bonds now (the bond formation
    /// rule, decided by the caller; ignored when bonds are off).
    pub bonds_form: bool,
}

/// Evaluate all pair forces for the current positions and (half-step) velocities.
/// Runs on the fastest [`Backend`].
///
/// # Panics
/// If a pair names a particle that does not exist or the pair arrays differ in length.
pub fn compute(
    c: &Coefficients,
    step: &PairStep,
    kin: &Kinematics,
    pairs: &mut PairList,
    loads: &mut Loads,
) -> PairStats {
    compute_on(Backend::detect(), c, step, kin, pairs, loads)
}

/// [`compute`] on a chosen backend (both give the same bits; tests compare them).
///
/// # Panics
/// As [`compute`], and if `backend` is not supported by this CPU.
pub fn compute_on(
    backend: Backend,
    c: &Coefficients,
    step: &PairStep,
    kin: &Kinematics,
    pairs: &mut PairList,
    loads: &mut Loads,
) -> PairStats {
    let n = kin.x.len();
    assert!(
        [kin.y.len(), kin.vx.len(), kin.vy.len(), kin.omega.len()]
            .iter()
            .all(|&m| m == n)
            && loads.fx.len() >= n
            && loads.fy.len() >= n
            && loads.torque.len() >= n,
        "kinematics and loads must all have {n} particles"
    );
    let np = pairs.len();
    assert!(
        [
            pairs.j.len(),
            pairs.image_x.len(),
            pairs.image_y.len(),
            pairs.tangential.len(),
            pairs.bond.len(),
            pairs.rotation.len()
        ]
        .iter()
        .all(|&m| m == np),
        "pair arrays of unequal length"
    );
    // The lanes gather by index without bounds checks: the kernel checks
    // every index before it reads (`pipeline::evaluate`, in the backend's
    // instruction set).
    assert!(
        backend.supported(),
        "the {backend} backend asked for on a CPU without it"
    );
    let l = c.laws;
    let step = Step { c, pair: *step };
    macro_rules! dispatch {
        ($($e:literal $v:literal $f:literal $h:literal $b:literal),* $(,)?) => {
            match (l.elastic, l.viscous, l.friction, l.hamaker, l.bonds) {
                $(($e, $v, $f, $h, $b) => run::<$e, $v, $f, $h, $b>(backend, &step, kin, pairs, loads),)*
            }
        };
    }
    dispatch!(
        false false false false false, false false false false true,
        false false false true false, false false false true true,
        false false true false false, false false true false true,
        false false true true false, false false true true true,
        false true false false false, false true false false true,
        false true false true false, false true false true true,
        false true true false false, false true true false true,
        false true true true false, false true true true true,
        true false false false false, true false false false true,
        true false false true false, true false false true true,
        true false true false false, true false true false true,
        true false true true false, true false true true true,
        true true false false false, true true false false true,
        true true false true false, true true false true true,
        true true true false false, true true true false true,
        true true true true false, true true true true true,
    )
}

/// The scalar inputs of one evaluation, as [`compute`] takes them.
#[derive(Clone, Copy)]
struct Step<'a> {
    c: &'a Coefficients,
    pair: PairStep,
}

#[inline(always)]
fn run<const E: bool, const V: bool, const F: bool, const H: bool, const B: bool>(
    backend: Backend,
    step: &Step,
    kin: &Kinematics,
    pairs: &mut PairList,
    loads: &mut Loads,
) -> PairStats {
    match backend {
        // SAFETY: `compute_on` checked the lengths of every array (the
        // kernel checks the indices); the FMA instance runs only on a CPU
        // that has FMA.
        Backend::Portable => unsafe {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("fma") {
                return kernel_portable_fma::<E, V, F, H, B>(step, kin, pairs, loads);
            }
            // Without FMA in hardware `mul_add` is a correctly rounded
            // library call: the same bits, slowly.
            pipeline::evaluate::<Portable, E, V, F, H, B>(step, kin, pairs, loads)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, and `compute_on` checked that the CPU has AVX2 and FMA.
        Backend::Avx2 => unsafe { kernel_avx2::<E, V, F, H, B>(step, kin, pairs, loads) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, and `compute_on` checked that the CPU has AVX-512.
        Backend::Avx512 => unsafe { kernel_avx512::<E, V, F, H, B>(step, kin, pairs, loads) },
        #[cfg(target_arch = "aarch64")]
        // SAFETY: as above; NEON is part of the aarch64 baseline.
        Backend::Neon => unsafe {
            pipeline::evaluate::<lanes::Neon, E, V, F, H, B>(step, kin, pairs, loads)
        },
        // `compute_on` checked that the CPU supports the backend.
        #[allow(unreachable_patterns)]
        _ => unreachable!("{backend} is not a backend of this architecture"),
    }
}

/// A kernel instance compiled with the given CPU features (x86-64 only).
macro_rules! kernel_with {
    ($(#[$doc:meta])* $name:ident, $lanes:ty, $features:literal) => {
        $(#[$doc])*
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        unsafe fn $name<const E: bool, const V: bool, const F: bool, const H: bool, const B: bool>(
            step: &Step,
            kin: &Kinematics,
            pairs: &mut PairList,
            loads: &mut Loads,
        ) -> PairStats {
            unsafe { pipeline::evaluate::<$lanes, E, V, F, H, B>(step, kin, pairs, loads) }
        }
    };
}

kernel_with!(
    /// The AVX-512 lanes.
    kernel_avx512,
    lanes::Avx512,
    "avx512f,avx512vl,avx512bw,avx512dq,popcnt"
);
kernel_with!(
    /// The AVX2 lanes (two 256-bit halves per vector) with FMA.
    kernel_avx2,
    lanes::Avx2,
    "avx2,fma,popcnt"
);
kernel_with!(
    /// The portable lanes with the CPU's fused multiply-add (every x86-64
    /// since 2013), which the kernel's `a b + c` need to be fast off AVX-512.
    kernel_portable_fma,
    Portable,
    "fma"
);
