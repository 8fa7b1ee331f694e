//! Eight f64 lanes for the pair kernel and the integrator: AVX-512, AVX2 +
//! FMA or NEON where the CPU has them, a portable emulation everywhere else,
//! with bit-identical results.
//!
//! Every operation here is either exact (loads, stores, gathers, selects,
//! sign-bit operations, comparisons) or a single correctly rounded IEEE 754
//! operation (+, −, ×, ÷, √, and the fused a b ± c, which the portable
//! lanes compute with `f64::mul_add`): a lane computes the same bits
//! whichever implementation runs it. `max` is defined as `a > b ? a : b`
//! (the semantics of `vmaxpd`), and every other implementation does exactly
//! that.
//!
//! A kernel is written once against [`Lanes`] and instantiated for each
//! implementation; the instances that need CPU features are compiled inside
//! `#[target_feature]` functions and chosen at run time ([`Backend::detect`]).
//!
//! - `portable.rs`: `[f64; 8]`, any CPU (with the CPU's FMA on x86-64 where it has one);
//! - `avx512.rs`: one `__m512d` per vector, `__mmask8` masks;
//! - `avx2.rs`: two `__m256d` per vector (x86-64 with AVX2 and FMA);
//! - `neon.rs`: four `float64x2_t` per vector (aarch64, where NEON is baseline).

mod portable;
pub use portable::Portable;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
#[cfg(target_arch = "x86_64")]
pub use avx2::Avx2;
#[cfg(target_arch = "x86_64")]
pub use avx512::Avx512;

#[cfg(target_arch = "aarch64")]
mod neon;
#[cfg(target_arch = "aarch64")]
pub use neon::Neon;

use std::sync::atomic::{AtomicU8, Ordering};

/// Which implementation of the lanes runs the kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Backend {
    /// Plain Rust on `[f64; 8]`, any CPU.
    Portable,
    /// AVX2 and FMA intrinsics, two 256-bit halves per vector (x86-64; with
    /// POPCNT, which every such CPU has).
    Avx2,
    /// AVX-512 (F, VL, BW, DQ) intrinsics (x86-64).
    Avx512,
    /// NEON intrinsics, four 128-bit quarters per vector (aarch64).
    Neon,
}

/// The backend every new simulation takes, when one was preferred
/// ([`Backend::prefer`]); 0 when none was.
static PREFERRED: AtomicU8 = AtomicU8::new(0);

impl Backend {
    /// Every backend, in order of preference (fastest last).
    pub const ALL: [Backend; 4] = [
        Backend::Portable,
        Backend::Neon,
        Backend::Avx2,
        Backend::Avx512,
    ];

    /// The name users type and read (`portable`, `avx2`, `avx512`, `neon`).
    pub fn name(self) -> &'static str {
        match self {
            Backend::Portable => "portable",
            Backend::Avx2 => "avx2",
            Backend::Avx512 => "avx512",
            Backend::Neon => "neon",
        }
    }

    /// The backend of a name ([`Backend::name`]).
    pub fn from_name(name: &str) -> Option<Backend> {
        Backend::ALL.into_iter().find(|b| b.name() == name)
    }

    /// Whether this CPU can run it (detection is cached by std).
    pub fn supported(self) -> bool {
        match self {
            Backend::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2 => {
                std::is_x86_feature_detected!("avx2")
                    && std::is_x86_feature_detected!("fma")
                    && std::is_x86_feature_detected!("popcnt")
            }
            #[cfg(target_arch = "x86_64")]
            Backend::Avx512 => {
                std::is_x86_feature_detected!("avx512f")
                    && std::is_x86_feature_detected!("avx512vl")
                    && std::is_x86_feature_detected!("avx512bw")
                    && std::is_x86_feature_detected!("avx512dq")
                    && std::is_x86_feature_detected!("popcnt")
            }
            // NEON (Advanced SIMD) is part of the aarch64 baseline.
            #[cfg(target_arch = "aarch64")]
            Backend::Neon => true,
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }

    /// The fastest implementation this CPU supports.
    pub fn best() -> Backend {
        Backend::ALL
            .into_iter()
            .rev()
            .find(|b| b.supported())
            .unwrap_or(Backend::Portable)
    }

    /// The backend new simulations run on: the one preferred by
    /// [`Backend::prefer`], else the fastest this CPU supports.
    #[inline]
    pub fn detect() -> Backend {
        match PREFERRED.load(Ordering::Relaxed) {
            0 => Backend::best(),
            k => Backend::ALL[usize::from(k - 1)],
        }
    }

    /// Run every simulation made from now on on `backend` (`None`: the
    /// fastest). All give the same bits; this is for measuring them side by
    /// side. Fails, changing nothing, if the CPU does not support it.
    pub fn prefer(backend: Option<Backend>) -> Result<(), UnsupportedBackend> {
        let code = match backend {
            None => 0,
            Some(b) if b.supported() => {
                1 + Backend::ALL.iter().position(|&a| a == b).expect("in ALL") as u8
            }
            Some(b) => return Err(UnsupportedBackend(b)),
        };
        PREFERRED.store(code, Ordering::Relaxed);
        Ok(())
    }

    /// Every backend this CPU can run (the portable one first, the fastest last).
    pub fn available() -> Vec<Backend> {
        Backend::ALL.into_iter().filter(|b| b.supported()).collect()
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A backend asked for on a CPU that cannot run it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnsupportedBackend(pub Backend);

impl std::fmt::Display for UnsupportedBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the {} backend is not supported by this CPU (it has: {})",
            self.0,
            Backend::available()
                .iter()
                .map(|b| b.name())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

impl std::error::Error for UnsupportedBackend {}

/// Lanes per vector.
pub const WIDTH: usize = 8;

/// Eight f64 lanes, eight u32 indices and a mask of the eight lanes (an
/// `u8`, bit l for lane l, where the CPU has mask registers; the comparison's
/// all-ones lanes where masks are vectors, so that a select needs no
/// conversion).
///
/// # Safety
/// Implementations may require CPU features: call them only from code that
/// runs after [`Backend::detect`] said so. Pointer arguments must be valid
/// for the lanes they touch (`*_n` variants: the first `n` lanes only).
// Every method shares the contract above (one `# Safety` section for all).
#[allow(clippy::missing_safety_doc)]
pub unsafe trait Lanes {
    type F: Copy;
    type I: Copy;
    /// Window indices (see [`Lanes::window`]).
    type W: Copy;
    /// A mask of the lanes.
    type M: Copy;

    unsafe fn splat(x: f64) -> Self::F;
    unsafe fn load(p: *const f64) -> Self::F;
    /// The first `n` lanes from memory, zero beyond.
    unsafe fn load_n(p: *const f64, n: usize) -> Self::F;
    unsafe fn store(p: *mut f64, v: Self::F);
    /// Store the first `n` lanes only.
    unsafe fn store_n(p: *mut f64, v: Self::F, n: usize);
    unsafe fn load_index(p: *const u32) -> Self::I;
    /// The first `n` indices, zero beyond.
    unsafe fn load_index_n(p: *const u32, n: usize) -> Self::I;
    /// `base[idx[l]]` in every lane.
    unsafe fn gather(base: *const f64, idx: Self::I) -> Self::F;
    /// Indices relative to `origin`, for [`Lanes::window`]: `idx[l] − origin`
    /// (only the low four bits are used there).
    unsafe fn window_index(idx: Self::I, origin: u32) -> Self::W;
    /// `(base[4 idx[l]], base[4 idx[l] + 1])` in every lane: two neighbouring
    /// values of records of four (the packed x, y, v_x, v_y of the kernel),
    /// what two [`Lanes::gather`]s of strided arrays give, with one load of
    /// 16 bytes per lane.
    unsafe fn gather_pair(base: *const f64, idx: Self::I) -> (Self::F, Self::F);
    /// Whether [`Lanes::window`] is cheaper than gathering (two loads and a
    /// permute on AVX-512; elsewhere it would be a gather of its own).
    const WINDOW: bool;
    /// `base[w[l] mod 16]` in every lane, from the sixteen f64s at `base`,
    /// all of which must be readable: what [`Lanes::gather`] gives at
    /// `base − origin` for indices in `origin .. origin + 16`, with two loads
    /// and a permute in place of eight loads.
    unsafe fn window(base: *const f64, w: Self::W) -> Self::F;

    unsafe fn add(a: Self::F, b: Self::F) -> Self::F;
    unsafe fn sub(a: Self::F, b: Self::F) -> Self::F;
    unsafe fn mul(a: Self::F, b: Self::F) -> Self::F;
    unsafe fn div(a: Self::F, b: Self::F) -> Self::F;
    /// a b + c, rounded once.
    unsafe fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F;
    /// a b − c, rounded once.
    unsafe fn fms(a: Self::F, b: Self::F, c: Self::F) -> Self::F;
    unsafe fn sqrt(a: Self::F) -> Self::F;
    /// `a > b ? a : b`.
    unsafe fn max(a: Self::F, b: Self::F) -> Self::F;
    /// Sign bit cleared.
    unsafe fn abs(a: Self::F) -> Self::F;
    /// Sign bit flipped.
    unsafe fn neg(a: Self::F) -> Self::F;
    /// Magnitude of `mag`, sign of `sign`.
    unsafe fn copysign(mag: Self::F, sign: Self::F) -> Self::F;

    unsafe fn lt(a: Self::F, b: Self::F) -> Self::M;
    unsafe fn gt(a: Self::F, b: Self::F) -> Self::M;
    unsafe fn ge(a: Self::F, b: Self::F) -> Self::M;
    /// `m ? a : b` per lane.
    unsafe fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F;
    /// `m ? a : 0` per lane.
    unsafe fn keep(m: Self::M, a: Self::F) -> Self::F;

    /// Lanes set in both.
    unsafe fn and(a: Self::M, b: Self::M) -> Self::M;
    /// Lanes set in either.
    unsafe fn or(a: Self::M, b: Self::M) -> Self::M;
    /// Lanes set in `a` and not in `b`.
    unsafe fn and_not(a: Self::M, b: Self::M) -> Self::M;
    /// The mask as bits, bit l for lane l.
    unsafe fn bits(m: Self::M) -> u8;
    /// The mask of bits, bit l for lane l.
    unsafe fn mask(bits: u8) -> Self::M;
    /// Whether no lane is set.
    unsafe fn none(m: Self::M) -> bool;
    /// Lanes set.
    unsafe fn count(m: Self::M) -> u32;

    /// Lanes whose byte `p[l]` equals `v` (first `n` lanes; the others clear).
    unsafe fn bytes_eq_n(p: *const u8, v: u8, n: usize) -> Self::M;
    unsafe fn bytes_eq(p: *const u8, v: u8) -> Self::M;
    /// Write `one` where `a` is set, `two` where `b` is set and not `a`, 0
    /// elsewhere, into the first `n` bytes at `p`.
    unsafe fn store_bytes_n(p: *mut u8, a: Self::M, one: u8, b: Self::M, two: u8, n: usize);

    /// Eight records of four, `(a[l], b[l], c[l], d[l])` for lane l, at `p`
    /// (32 contiguous f64s): the pair forces for the sum into particles.
    unsafe fn store_records(p: *mut f64, a: Self::F, b: Self::F, c: Self::F, d: Self::F);
    /// Eight records of two, `(a[l], b[l])`, at `p` (16 contiguous f64s).
    unsafe fn store_pairs(p: *mut f64, a: Self::F, b: Self::F);

    /// The lanes, for reductions done in a fixed order by the caller.
    unsafe fn to_array(v: Self::F) -> [f64; WIDTH];
}

/// The mask of the first `n` lanes, as bits.
#[inline(always)]
pub(crate) fn tail(n: usize) -> u8 {
    if n >= WIDTH {
        0xff
    } else {
        ((1u16 << n) - 1) as u8
    }
}

/// Eight indices from memory.
///
/// # Safety
/// `p` is valid for eight reads.
#[inline(always)]
pub(crate) unsafe fn indices(p: *const u32) -> [u32; WIDTH] {
    unsafe { std::ptr::read_unaligned(p as *const [u32; WIDTH]) }
}

/// The first `n` indices from memory, zero beyond.
///
/// # Safety
/// `p` is valid for `n` reads.
#[inline(always)]
pub(crate) unsafe fn indices_n(p: *const u32, n: usize) -> [u32; WIDTH] {
    let mut out = [0u32; WIDTH];
    for (l, o) in out.iter_mut().enumerate().take(n) {
        *o = unsafe { *p.add(l) };
    }
    out
}

/// Sum of eight lanes in a fixed order, ((0+1)+(2+3))+((4+5)+(6+7)).
#[inline(always)]
pub fn sum8(a: [f64; WIDTH]) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}
