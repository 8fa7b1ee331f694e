//! Eight f64 lanes for the pair kernel: AVX-512 where the CPU has it, a
//! portable emulation everywhere else, with bit-identical results.
//!
//! Every operation here is either exact (loads, stores, gathers, selects,
//! sign-bit operations, comparisons) or a single correctly rounded IEEE 754
//! operation (+, −, ×, ÷, √, and the fused a b ± c, which the portable
//! lanes compute with `f64::mul_add`): a lane computes the same bits
//! whichever implementation runs it. `max` is defined as `a > b ? a : b`
//! (the semantics of `vmaxpd`), and the portable version does exactly that.
//!
//! A kernel is written once against [`Lanes`] and instantiated for each
//! implementation; the AVX-512 instance is compiled inside a
//! `#[target_feature]` function and chosen at run time
//! ([`Backend::detect`]).

/// Which implementation of the lanes runs the kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// Plain Rust on `[f64; 8]`, any CPU.
    Portable,
    /// AVX-512 (F, VL, BW, DQ) intrinsics.
    Avx512,
}

impl Backend {
    /// The fastest implementation this CPU supports (detection is cached by std).
    #[inline]
    pub fn detect() -> Backend {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512vl")
                && std::is_x86_feature_detected!("avx512bw")
                && std::is_x86_feature_detected!("avx512dq")
            {
                return Backend::Avx512;
            }
        }
        Backend::Portable
    }

    /// Every backend this CPU can run (the portable one first).
    pub fn available() -> Vec<Backend> {
        let mut v = vec![Backend::Portable];
        if Backend::detect() == Backend::Avx512 {
            v.push(Backend::Avx512);
        }
        v
    }
}

/// Lanes per vector.
pub const WIDTH: usize = 8;

/// Eight f64 lanes and eight u32 indices; masks are `u8`, bit l for lane l.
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

    unsafe fn lt(a: Self::F, b: Self::F) -> u8;
    unsafe fn gt(a: Self::F, b: Self::F) -> u8;
    unsafe fn ge(a: Self::F, b: Self::F) -> u8;
    /// `m ? a : b` per lane.
    unsafe fn select(m: u8, a: Self::F, b: Self::F) -> Self::F;
    /// `m ? a : 0` per lane.
    unsafe fn keep(m: u8, a: Self::F) -> Self::F;

    /// Lanes whose byte `p[l]` equals `v` (first `n` lanes; the others clear).
    unsafe fn bytes_eq_n(p: *const u8, v: u8, n: usize) -> u8;
    unsafe fn bytes_eq(p: *const u8, v: u8) -> u8;
    /// Write `one` where `a` is set, `two` where `b` is set and not `a`, 0
    /// elsewhere, into the first `n` bytes at `p`.
    unsafe fn store_bytes_n(p: *mut u8, a: u8, one: u8, b: u8, two: u8, n: usize);

    /// Eight records of four, `(a[l], b[l], c[l], d[l])` for lane l, at `p`
    /// (32 contiguous f64s): the pair forces for the sum into particles.
    unsafe fn store_records(p: *mut f64, a: Self::F, b: Self::F, c: Self::F, d: Self::F);
    /// Eight records of two, `(a[l], b[l])`, at `p` (16 contiguous f64s).
    unsafe fn store_pairs(p: *mut f64, a: Self::F, b: Self::F);

    /// The lanes, for reductions done in a fixed order by the caller.
    unsafe fn to_array(v: Self::F) -> [f64; WIDTH];
}

/// Sum of eight lanes in a fixed order, ((0+1)+(2+3))+((4+5)+(6+7)).
#[inline(always)]
pub fn sum8(a: [f64; WIDTH]) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// The portable implementation: eight plain f64s.
#[derive(Clone, Copy, Debug)]
pub struct Portable;

macro_rules! lanewise {
    (|$($a:ident),+| $e:expr) => {{
        let mut out = [0.0f64; WIDTH];
        for l in 0..WIDTH {
            $(let $a = $a[l];)+
            out[l] = $e;
        }
        out
    }};
}

macro_rules! maskwise {
    (|$($a:ident),+| $e:expr) => {{
        let mut out = 0u8;
        for l in 0..WIDTH {
            $(let $a = $a[l];)+
            out |= (($e) as u8) << l;
        }
        out
    }};
}

unsafe impl Lanes for Portable {
    type F = [f64; WIDTH];
    type I = [u32; WIDTH];
    type W = [u32; WIDTH];

    #[inline(always)]
    unsafe fn splat(x: f64) -> Self::F {
        [x; WIDTH]
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self::F {
        unsafe { std::ptr::read_unaligned(p as *const [f64; WIDTH]) }
    }
    #[inline(always)]
    unsafe fn load_n(p: *const f64, n: usize) -> Self::F {
        let mut out = [0.0; WIDTH];
        for (l, o) in out.iter_mut().enumerate().take(n) {
            *o = unsafe { *p.add(l) };
        }
        out
    }
    #[inline(always)]
    unsafe fn store(p: *mut f64, v: Self::F) {
        unsafe { std::ptr::write_unaligned(p as *mut [f64; WIDTH], v) }
    }
    #[inline(always)]
    unsafe fn store_n(p: *mut f64, v: Self::F, n: usize) {
        for (l, &x) in v.iter().enumerate().take(n) {
            unsafe { *p.add(l) = x };
        }
    }
    #[inline(always)]
    unsafe fn load_index(p: *const u32) -> Self::I {
        unsafe { std::ptr::read_unaligned(p as *const [u32; WIDTH]) }
    }
    #[inline(always)]
    unsafe fn load_index_n(p: *const u32, n: usize) -> Self::I {
        let mut out = [0u32; WIDTH];
        for (l, o) in out.iter_mut().enumerate().take(n) {
            *o = unsafe { *p.add(l) };
        }
        out
    }
    #[inline(always)]
    unsafe fn gather(base: *const f64, idx: Self::I) -> Self::F {
        let mut out = [0.0; WIDTH];
        for l in 0..WIDTH {
            out[l] = unsafe { *base.add(idx[l] as usize) };
        }
        out
    }
    #[inline(always)]
    unsafe fn window_index(idx: Self::I, origin: u32) -> Self::W {
        idx.map(|i| i.wrapping_sub(origin))
    }
    #[inline(always)]
    unsafe fn window(base: *const f64, w: Self::W) -> Self::F {
        w.map(|k| unsafe { *base.add((k % 16) as usize) })
    }
    #[inline(always)]
    unsafe fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        lanewise!(|a, b, c| a.mul_add(b, c))
    }
    #[inline(always)]
    unsafe fn fms(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        lanewise!(|a, b, c| a.mul_add(b, -c))
    }
    #[inline(always)]
    unsafe fn add(a: Self::F, b: Self::F) -> Self::F {
        lanewise!(|a, b| a + b)
    }
    #[inline(always)]
    unsafe fn sub(a: Self::F, b: Self::F) -> Self::F {
        lanewise!(|a, b| a - b)
    }
    #[inline(always)]
    unsafe fn mul(a: Self::F, b: Self::F) -> Self::F {
        lanewise!(|a, b| a * b)
    }
    #[inline(always)]
    unsafe fn div(a: Self::F, b: Self::F) -> Self::F {
        lanewise!(|a, b| a / b)
    }
    #[inline(always)]
    unsafe fn sqrt(a: Self::F) -> Self::F {
        lanewise!(|a| a.sqrt())
    }
    #[inline(always)]
    unsafe fn max(a: Self::F, b: Self::F) -> Self::F {
        lanewise!(|a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    unsafe fn abs(a: Self::F) -> Self::F {
        lanewise!(|a| a.abs())
    }
    #[inline(always)]
    unsafe fn neg(a: Self::F) -> Self::F {
        lanewise!(|a| -a)
    }
    #[inline(always)]
    unsafe fn copysign(mag: Self::F, sign: Self::F) -> Self::F {
        lanewise!(|mag, sign| mag.copysign(sign))
    }
    #[inline(always)]
    unsafe fn lt(a: Self::F, b: Self::F) -> u8 {
        maskwise!(|a, b| a < b)
    }
    #[inline(always)]
    unsafe fn gt(a: Self::F, b: Self::F) -> u8 {
        maskwise!(|a, b| a > b)
    }
    #[inline(always)]
    unsafe fn ge(a: Self::F, b: Self::F) -> u8 {
        maskwise!(|a, b| a >= b)
    }
    #[inline(always)]
    unsafe fn select(m: u8, a: Self::F, b: Self::F) -> Self::F {
        let mut out = [0.0; WIDTH];
        for l in 0..WIDTH {
            out[l] = if m >> l & 1 != 0 { a[l] } else { b[l] };
        }
        out
    }
    #[inline(always)]
    unsafe fn keep(m: u8, a: Self::F) -> Self::F {
        unsafe { Self::select(m, a, [0.0; WIDTH]) }
    }
    #[inline(always)]
    unsafe fn bytes_eq_n(p: *const u8, v: u8, n: usize) -> u8 {
        let mut out = 0u8;
        for l in 0..n.min(WIDTH) {
            out |= ((unsafe { *p.add(l) } == v) as u8) << l;
        }
        out
    }
    #[inline(always)]
    unsafe fn bytes_eq(p: *const u8, v: u8) -> u8 {
        unsafe { Self::bytes_eq_n(p, v, WIDTH) }
    }
    #[inline(always)]
    unsafe fn store_bytes_n(p: *mut u8, a: u8, one: u8, b: u8, two: u8, n: usize) {
        for l in 0..n.min(WIDTH) {
            let v = if a >> l & 1 != 0 {
                one
            } else if b >> l & 1 != 0 {
                two
            } else {
                0
            };
            unsafe { *p.add(l) = v };
        }
    }
    #[inline(always)]
    unsafe fn store_records(p: *mut f64, a: Self::F, b: Self::F, c: Self::F, d: Self::F) {
        for l in 0..WIDTH {
            unsafe {
                *p.add(4 * l) = a[l];
                *p.add(4 * l + 1) = b[l];
                *p.add(4 * l + 2) = c[l];
                *p.add(4 * l + 3) = d[l];
            }
        }
    }
    #[inline(always)]
    unsafe fn store_pairs(p: *mut f64, a: Self::F, b: Self::F) {
        for l in 0..WIDTH {
            unsafe {
                *p.add(2 * l) = a[l];
                *p.add(2 * l + 1) = b[l];
            }
        }
    }
    #[inline(always)]
    unsafe fn to_array(v: Self::F) -> [f64; WIDTH] {
        v
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx512::Avx512;

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Lanes, WIDTH};
    use std::arch::x86_64::*;

    /// AVX-512 lanes: `__m512d`, `__mmask8`, `__m256i`.
    #[derive(Clone, Copy, Debug)]
    pub struct Avx512;

    #[inline(always)]
    fn tail(n: usize) -> u8 {
        if n >= WIDTH {
            0xff
        } else {
            ((1u16 << n) - 1) as u8
        }
    }

    /// (a₀, b₀, …, a₃, b₃) and (a₄, b₄, …, a₇, b₇): two two-source permutes.
    #[inline]
    #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
    fn interleave(a: __m512d, b: __m512d) -> (__m512d, __m512d) {
        let lo = _mm512_set_epi64(11, 3, 10, 2, 9, 1, 8, 0);
        let hi = _mm512_set_epi64(15, 7, 14, 6, 13, 5, 12, 4);
        (
            _mm512_permutex2var_pd(a, lo, b),
            _mm512_permutex2var_pd(a, hi, b),
        )
    }

    unsafe impl Lanes for Avx512 {
        type F = __m512d;
        type I = __m256i;
        type W = __m512i;

        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn splat(x: f64) -> Self::F {
            _mm512_set1_pd(x)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn load(p: *const f64) -> Self::F {
            unsafe { _mm512_loadu_pd(p) }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn load_n(p: *const f64, n: usize) -> Self::F {
            unsafe { _mm512_maskz_loadu_pd(tail(n), p) }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn store(p: *mut f64, v: Self::F) {
            unsafe { _mm512_storeu_pd(p, v) }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn store_n(p: *mut f64, v: Self::F, n: usize) {
            unsafe { _mm512_mask_storeu_pd(p, tail(n), v) }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn load_index(p: *const u32) -> Self::I {
            unsafe { _mm256_loadu_si256(p as *const __m256i) }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn load_index_n(p: *const u32, n: usize) -> Self::I {
            unsafe { _mm256_maskz_loadu_epi32(tail(n), p as *const i32) }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn gather(base: *const f64, idx: Self::I) -> Self::F {
            unsafe { _mm512_i32gather_pd::<8>(idx, base) }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn window_index(idx: Self::I, origin: u32) -> Self::W {
            _mm512_cvtepu32_epi64(_mm256_sub_epi32(idx, _mm256_set1_epi32(origin as i32)))
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn window(base: *const f64, w: Self::W) -> Self::F {
            unsafe {
                _mm512_permutex2var_pd(_mm512_loadu_pd(base), w, _mm512_loadu_pd(base.add(8)))
            }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn add(a: Self::F, b: Self::F) -> Self::F {
            _mm512_add_pd(a, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
            _mm512_fmadd_pd(a, b, c)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn fms(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
            _mm512_fmsub_pd(a, b, c)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn sub(a: Self::F, b: Self::F) -> Self::F {
            _mm512_sub_pd(a, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn mul(a: Self::F, b: Self::F) -> Self::F {
            _mm512_mul_pd(a, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn div(a: Self::F, b: Self::F) -> Self::F {
            _mm512_div_pd(a, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn sqrt(a: Self::F) -> Self::F {
            _mm512_sqrt_pd(a)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn max(a: Self::F, b: Self::F) -> Self::F {
            // vmaxpd: a > b ? a : b (second operand on NaN or equal).
            _mm512_max_pd(a, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn abs(a: Self::F) -> Self::F {
            _mm512_abs_pd(a)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn neg(a: Self::F) -> Self::F {
            _mm512_xor_pd(a, _mm512_set1_pd(-0.0))
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn copysign(mag: Self::F, sign: Self::F) -> Self::F {
            let s = _mm512_set1_pd(-0.0);
            _mm512_or_pd(_mm512_andnot_pd(s, mag), _mm512_and_pd(s, sign))
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn lt(a: Self::F, b: Self::F) -> u8 {
            _mm512_cmp_pd_mask::<_CMP_LT_OQ>(a, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn gt(a: Self::F, b: Self::F) -> u8 {
            _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn ge(a: Self::F, b: Self::F) -> u8 {
            _mm512_cmp_pd_mask::<_CMP_GE_OQ>(a, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn select(m: u8, a: Self::F, b: Self::F) -> Self::F {
            _mm512_mask_blend_pd(m, b, a)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn keep(m: u8, a: Self::F) -> Self::F {
            _mm512_maskz_mov_pd(m, a)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn bytes_eq_n(p: *const u8, v: u8, n: usize) -> u8 {
            let b = unsafe { _mm_maskz_loadu_epi8(tail(n) as u16, p as *const i8) };
            (_mm_cmpeq_epi8_mask(b, _mm_set1_epi8(v as i8)) as u8) & tail(n)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn bytes_eq(p: *const u8, v: u8) -> u8 {
            let b = unsafe { _mm_loadl_epi64(p as *const __m128i) };
            _mm_cmpeq_epi8_mask(b, _mm_set1_epi8(v as i8)) as u8
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn store_bytes_n(p: *mut u8, a: u8, one: u8, b: u8, two: u8, n: usize) {
            let v = _mm_mask_blend_epi8(
                a as u16,
                _mm_maskz_mov_epi8(b as u16, _mm_set1_epi8(two as i8)),
                _mm_set1_epi8(one as i8),
            );
            // A whole chunk as one 8-byte store: a masked 16-byte store would
            // stall the next chunk's load of the 8 bytes after it.
            if n >= WIDTH {
                unsafe { _mm_storel_epi64(p as *mut __m128i, v) }
            } else {
                unsafe { _mm_mask_storeu_epi8(p as *mut i8, tail(n) as u16, v) }
            }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn store_records(p: *mut f64, a: Self::F, b: Self::F, c: Self::F, d: Self::F) {
            // Interleave (a, b) and (c, d) by pairs of lanes, then the pairs
            // into records: eight two-source permutes, four 64-byte stores.
            let (ab_lo, ab_hi) = interleave(a, b);
            let (cd_lo, cd_hi) = interleave(c, d);
            let first = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0);
            let second = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);
            unsafe {
                _mm512_storeu_pd(p, _mm512_permutex2var_pd(ab_lo, first, cd_lo));
                _mm512_storeu_pd(p.add(8), _mm512_permutex2var_pd(ab_lo, second, cd_lo));
                _mm512_storeu_pd(p.add(16), _mm512_permutex2var_pd(ab_hi, first, cd_hi));
                _mm512_storeu_pd(p.add(24), _mm512_permutex2var_pd(ab_hi, second, cd_hi));
            }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn store_pairs(p: *mut f64, a: Self::F, b: Self::F) {
            // Two two-source permutes, two 64-byte stores.
            let (lo, hi) = interleave(a, b);
            unsafe {
                _mm512_storeu_pd(p, lo);
                _mm512_storeu_pd(p.add(8), hi);
            }
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
        unsafe fn to_array(v: Self::F) -> [f64; WIDTH] {
            let mut out = [0.0; WIDTH];
            unsafe { _mm512_storeu_pd(out.as_mut_ptr(), v) };
            out
        }
    }
}
