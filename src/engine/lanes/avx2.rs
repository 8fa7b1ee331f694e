//! AVX2 + FMA lanes: each vector of eight f64 is two `__m256d` halves
//! (lanes 0–3 and 4–7), and so is a mask (all ones in a set lane, as
//! `vcmppd` leaves it), so that a comparison feeds a blend or an `and`
//! directly; masks become bits only to be counted or stored.
//!
//! Gathers are eight scalar loads, not `vgatherdpd`: the instruction is
//! microcoded on AMD before Zen 4 and slowed by the gather-data-sampling
//! mitigation on Intel's AVX2 cores, while scalar loads run at two or three
//! per cycle everywhere (and measured no slower on this project's machine:
//! docs/MODEL.md, the backends' table). The same values either way.

use super::{tail, Lanes, WIDTH};
use std::arch::x86_64::*;

/// AVX2 lanes (x86-64 with AVX2 and FMA).
#[derive(Clone, Copy, Debug)]
pub struct Avx2;

/// Eight f64 lanes as two 256-bit halves.
#[derive(Clone, Copy, Debug)]
pub struct F2(__m256d, __m256d);

/// A mask of eight lanes as two 256-bit halves, all ones in a set lane.
#[derive(Clone, Copy, Debug)]
pub struct M2(__m256d, __m256d);

/// Lane masks of a nibble: entry k has all ones in the 64-bit lanes l with
/// bit l of k set.
#[repr(C, align(32))]
struct MaskTable([[u64; 4]; 16]);

static NIBBLE: MaskTable = {
    let mut t = [[0u64; 4]; 16];
    let mut k = 0;
    while k < 16 {
        let mut l = 0;
        while l < 4 {
            if k >> l & 1 != 0 {
                t[k][l] = u64::MAX;
            }
            l += 1;
        }
        k += 1;
    }
    MaskTable(t)
};

/// The two halves' lane masks of `m`.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
fn expand(m: u8) -> (__m256d, __m256d) {
    let t = &NIBBLE.0;
    // SAFETY: the table is 32-byte aligned and every index is below 16.
    unsafe {
        (
            _mm256_load_pd(t[usize::from(m & 15)].as_ptr().cast()),
            _mm256_load_pd(t[usize::from(m >> 4)].as_ptr().cast()),
        )
    }
}

/// The 64-bit lane masks of the first `n` lanes, as integers (for the masked loads).
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
fn expand_i(n: usize) -> (__m256i, __m256i) {
    let (lo, hi) = expand(tail(n));
    (_mm256_castpd_si256(lo), _mm256_castpd_si256(hi))
}

/// The sign bit of every lane.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
fn sign() -> __m256d {
    _mm256_set1_pd(-0.0)
}

/// The all-ones lanes of a byte mask's first eight bytes (0xff or 0 each).
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
fn widen(bytes: __m128i) -> M2 {
    M2(
        _mm256_castsi256_pd(_mm256_cvtepi8_epi64(bytes)),
        _mm256_castsi256_pd(_mm256_cvtepi8_epi64(_mm_srli_si128::<4>(bytes))),
    )
}

/// The low eight bytes, one per lane: 0xff where bit l of `m` is set.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
fn byte_mask(m: u8) -> __m128i {
    let bit = _mm_set_epi8(0, 0, 0, 0, 0, 0, 0, 0, -128, 64, 32, 16, 8, 4, 2, 1);
    _mm_cmpeq_epi8(_mm_and_si128(_mm_set1_epi8(m as i8), bit), bit)
}

/// Four records of four from the halves of four vectors: a 4 × 4 transpose
/// of (a, b, c, d) into (a_l, b_l, c_l, d_l), l = 0 … 3, at `p`.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
unsafe fn transpose_store(p: *mut f64, a: __m256d, b: __m256d, c: __m256d, d: __m256d) {
    let ab_even = _mm256_unpacklo_pd(a, b); // a0 b0 a2 b2
    let ab_odd = _mm256_unpackhi_pd(a, b); // a1 b1 a3 b3
    let cd_even = _mm256_unpacklo_pd(c, d);
    let cd_odd = _mm256_unpackhi_pd(c, d);
    unsafe {
        _mm256_storeu_pd(p, _mm256_permute2f128_pd::<0x20>(ab_even, cd_even));
        _mm256_storeu_pd(p.add(4), _mm256_permute2f128_pd::<0x20>(ab_odd, cd_odd));
        _mm256_storeu_pd(p.add(8), _mm256_permute2f128_pd::<0x31>(ab_even, cd_even));
        _mm256_storeu_pd(p.add(12), _mm256_permute2f128_pd::<0x31>(ab_odd, cd_odd));
    }
}

/// Two records of two per half: (a_l, b_l), l = 0 … 3, at `p`.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
unsafe fn interleave_store(p: *mut f64, a: __m256d, b: __m256d) {
    let even = _mm256_unpacklo_pd(a, b); // a0 b0 a2 b2
    let odd = _mm256_unpackhi_pd(a, b); // a1 b1 a3 b3
    unsafe {
        _mm256_storeu_pd(p, _mm256_permute2f128_pd::<0x20>(even, odd));
        _mm256_storeu_pd(p.add(4), _mm256_permute2f128_pd::<0x31>(even, odd));
    }
}

/// Four values at `base[i]` for the four indices, by scalar loads.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
unsafe fn load4(base: *const f64, i: [u32; 4]) -> __m256d {
    unsafe {
        let lo = _mm_loadh_pd(
            _mm_load_sd(base.add(i[0] as usize)),
            base.add(i[1] as usize),
        );
        let hi = _mm_loadh_pd(
            _mm_load_sd(base.add(i[2] as usize)),
            base.add(i[3] as usize),
        );
        _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi)
    }
}

/// `(base[4 i], base[4 i + 1])` for four indices: the 16-byte records of
/// lanes 0 and 2 in one register, of lanes 1 and 3 in another, unpacked.
#[inline]
#[target_feature(enable = "avx2,fma,popcnt")]
unsafe fn pair4(base: *const f64, i: [u32; 4]) -> (__m256d, __m256d) {
    unsafe {
        let at = |l: usize| _mm_loadu_pd(base.add(4 * i[l] as usize));
        let even = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(at(0)), at(2));
        let odd = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(at(1)), at(3));
        (_mm256_unpacklo_pd(even, odd), _mm256_unpackhi_pd(even, odd))
    }
}

/// Apply an operation to both halves.
macro_rules! halves {
    (|$($a:ident),+| $e:expr) => {
        F2({ $(let $a = $a.0;)+ $e }, { $(let $a = $a.1;)+ $e })
    };
}

unsafe impl Lanes for Avx2 {
    type F = F2;
    type I = [u32; WIDTH];
    type W = [u32; WIDTH];
    type M = M2;

    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn splat(x: f64) -> Self::F {
        let v = _mm256_set1_pd(x);
        F2(v, v)
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn load(p: *const f64) -> Self::F {
        unsafe { F2(_mm256_loadu_pd(p), _mm256_loadu_pd(p.add(4))) }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn load_n(p: *const f64, n: usize) -> Self::F {
        // vmaskmovpd reads only the lanes of the mask (no fault beyond).
        let (lo, hi) = expand_i(n);
        unsafe { F2(_mm256_maskload_pd(p, lo), _mm256_maskload_pd(p.add(4), hi)) }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn store(p: *mut f64, v: Self::F) {
        unsafe {
            _mm256_storeu_pd(p, v.0);
            _mm256_storeu_pd(p.add(4), v.1);
        }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn store_n(p: *mut f64, v: Self::F, n: usize) {
        let (lo, hi) = expand_i(n);
        unsafe {
            _mm256_maskstore_pd(p, lo, v.0);
            _mm256_maskstore_pd(p.add(4), hi, v.1);
        }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn load_index(p: *const u32) -> Self::I {
        unsafe { super::indices(p) }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn load_index_n(p: *const u32, n: usize) -> Self::I {
        unsafe { super::indices_n(p, n) }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn gather(base: *const f64, idx: Self::I) -> Self::F {
        unsafe {
            F2(
                load4(base, [idx[0], idx[1], idx[2], idx[3]]),
                load4(base, [idx[4], idx[5], idx[6], idx[7]]),
            )
        }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn gather_pair(base: *const f64, idx: Self::I) -> (Self::F, Self::F) {
        unsafe {
            let (x0, y0) = pair4(base, [idx[0], idx[1], idx[2], idx[3]]);
            let (x1, y1) = pair4(base, [idx[4], idx[5], idx[6], idx[7]]);
            (F2(x0, x1), F2(y0, y1))
        }
    }
    const WINDOW: bool = false;
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn window_index(idx: Self::I, origin: u32) -> Self::W {
        idx.map(|i| i.wrapping_sub(origin) % 16)
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn window(base: *const f64, w: Self::W) -> Self::F {
        // Scalar loads are as cheap as any permute of sixteen values here.
        unsafe { Self::gather(base, w) }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn add(a: Self::F, b: Self::F) -> Self::F {
        halves!(|a, b| _mm256_add_pd(a, b))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn sub(a: Self::F, b: Self::F) -> Self::F {
        halves!(|a, b| _mm256_sub_pd(a, b))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn mul(a: Self::F, b: Self::F) -> Self::F {
        halves!(|a, b| _mm256_mul_pd(a, b))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn div(a: Self::F, b: Self::F) -> Self::F {
        halves!(|a, b| _mm256_div_pd(a, b))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        halves!(|a, b, c| _mm256_fmadd_pd(a, b, c))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn fms(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        halves!(|a, b, c| _mm256_fmsub_pd(a, b, c))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn sqrt(a: Self::F) -> Self::F {
        halves!(|a| _mm256_sqrt_pd(a))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn max(a: Self::F, b: Self::F) -> Self::F {
        // vmaxpd: a > b ? a : b (second operand on NaN or equal).
        halves!(|a, b| _mm256_max_pd(a, b))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn abs(a: Self::F) -> Self::F {
        halves!(|a| _mm256_andnot_pd(sign(), a))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn neg(a: Self::F) -> Self::F {
        halves!(|a| _mm256_xor_pd(a, sign()))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn copysign(mag: Self::F, sign_of: Self::F) -> Self::F {
        halves!(|mag, sign_of| _mm256_or_pd(
            _mm256_andnot_pd(sign(), mag),
            _mm256_and_pd(sign(), sign_of)
        ))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn lt(a: Self::F, b: Self::F) -> Self::M {
        M2(
            _mm256_cmp_pd::<_CMP_LT_OQ>(a.0, b.0),
            _mm256_cmp_pd::<_CMP_LT_OQ>(a.1, b.1),
        )
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn gt(a: Self::F, b: Self::F) -> Self::M {
        M2(
            _mm256_cmp_pd::<_CMP_GT_OQ>(a.0, b.0),
            _mm256_cmp_pd::<_CMP_GT_OQ>(a.1, b.1),
        )
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn ge(a: Self::F, b: Self::F) -> Self::M {
        M2(
            _mm256_cmp_pd::<_CMP_GE_OQ>(a.0, b.0),
            _mm256_cmp_pd::<_CMP_GE_OQ>(a.1, b.1),
        )
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F {
        F2(
            _mm256_blendv_pd(b.0, a.0, m.0),
            _mm256_blendv_pd(b.1, a.1, m.1),
        )
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn keep(m: Self::M, a: Self::F) -> Self::F {
        F2(_mm256_and_pd(m.0, a.0), _mm256_and_pd(m.1, a.1))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn and(a: Self::M, b: Self::M) -> Self::M {
        M2(_mm256_and_pd(a.0, b.0), _mm256_and_pd(a.1, b.1))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn or(a: Self::M, b: Self::M) -> Self::M {
        M2(_mm256_or_pd(a.0, b.0), _mm256_or_pd(a.1, b.1))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn and_not(a: Self::M, b: Self::M) -> Self::M {
        // vandnpd x, y = ¬x ∧ y.
        M2(_mm256_andnot_pd(b.0, a.0), _mm256_andnot_pd(b.1, a.1))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn bits(m: Self::M) -> u8 {
        (_mm256_movemask_pd(m.0) | _mm256_movemask_pd(m.1) << 4) as u8
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn mask(bits: u8) -> Self::M {
        let (lo, hi) = expand(bits);
        M2(lo, hi)
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn none(m: Self::M) -> bool {
        let any = _mm256_or_pd(m.0, m.1);
        _mm256_testz_pd(any, any) != 0
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn count(m: Self::M) -> u32 {
        unsafe { Self::bits(m) }.count_ones()
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn bytes_eq_n(p: *const u8, v: u8, n: usize) -> Self::M {
        let mut bytes = [0u8; WIDTH];
        for (l, b) in bytes.iter_mut().enumerate().take(n.min(WIDTH)) {
            *b = unsafe { *p.add(l) };
        }
        unsafe { Self::and(Self::bytes_eq(bytes.as_ptr(), v), Self::mask(tail(n))) }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn bytes_eq(p: *const u8, v: u8) -> Self::M {
        let b = unsafe { _mm_loadl_epi64(p as *const __m128i) };
        widen(_mm_cmpeq_epi8(b, _mm_set1_epi8(v as i8)))
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn store_bytes_n(p: *mut u8, a: Self::M, one: u8, b: Self::M, two: u8, n: usize) {
        let (ma, mb) = unsafe { (byte_mask(Self::bits(a)), byte_mask(Self::bits(b))) };
        let v = _mm_or_si128(
            _mm_and_si128(ma, _mm_set1_epi8(one as i8)),
            _mm_andnot_si128(ma, _mm_and_si128(mb, _mm_set1_epi8(two as i8))),
        );
        if n >= WIDTH {
            unsafe { _mm_storel_epi64(p as *mut __m128i, v) }
        } else {
            let mut bytes = [0u8; 16];
            unsafe { _mm_storeu_si128(bytes.as_mut_ptr() as *mut __m128i, v) };
            for (l, &x) in bytes.iter().enumerate().take(n) {
                unsafe { *p.add(l) = x };
            }
        }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn store_records(p: *mut f64, a: Self::F, b: Self::F, c: Self::F, d: Self::F) {
        unsafe {
            transpose_store(p, a.0, b.0, c.0, d.0);
            transpose_store(p.add(16), a.1, b.1, c.1, d.1);
        }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn store_pairs(p: *mut f64, a: Self::F, b: Self::F) {
        unsafe {
            interleave_store(p, a.0, b.0);
            interleave_store(p.add(8), a.1, b.1);
        }
    }
    #[inline]
    #[target_feature(enable = "avx2,fma,popcnt")]
    unsafe fn to_array(v: Self::F) -> [f64; WIDTH] {
        let mut out = [0.0; WIDTH];
        unsafe {
            _mm256_storeu_pd(out.as_mut_ptr(), v.0);
            _mm256_storeu_pd(out.as_mut_ptr().add(4), v.1);
        }
        out
    }
}
