//! AVX-512 lanes: one `__m512d` per vector, `__mmask8` masks.

use super::{tail, Lanes, WIDTH};
use std::arch::x86_64::*;

/// AVX-512 lanes: `__m512d`, `__mmask8`, `__m256i`.
#[derive(Clone, Copy, Debug)]
pub struct Avx512;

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
    type M = u8;

    #[inline(always)]
    unsafe fn and(a: u8, b: u8) -> u8 {
        a & b
    }
    #[inline(always)]
    unsafe fn or(a: u8, b: u8) -> u8 {
        a | b
    }
    #[inline(always)]
    unsafe fn and_not(a: u8, b: u8) -> u8 {
        a & !b
    }
    #[inline(always)]
    unsafe fn bits(m: u8) -> u8 {
        m
    }
    #[inline(always)]
    unsafe fn mask(bits: u8) -> u8 {
        bits
    }
    #[inline(always)]
    unsafe fn none(m: u8) -> bool {
        m == 0
    }
    #[inline(always)]
    unsafe fn count(m: u8) -> u32 {
        m.count_ones()
    }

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
    unsafe fn gather_pair(base: *const f64, idx: Self::I) -> (Self::F, Self::F) {
        // (x_l, y_l) of the even lanes in one register, of the odd ones in
        // another; unpacking them by 128-bit lane gives x and y in order.
        unsafe {
            let mut i = [0u32; WIDTH];
            _mm256_storeu_si256(i.as_mut_ptr() as *mut __m256i, idx);
            let at = |l: usize| _mm_loadu_pd(base.add(4 * i[l] as usize));
            let even = _mm512_insertf64x2::<3>(
                _mm512_insertf64x2::<2>(
                    _mm512_insertf64x2::<1>(_mm512_castpd128_pd512(at(0)), at(2)),
                    at(4),
                ),
                at(6),
            );
            let odd = _mm512_insertf64x2::<3>(
                _mm512_insertf64x2::<2>(
                    _mm512_insertf64x2::<1>(_mm512_castpd128_pd512(at(1)), at(3)),
                    at(5),
                ),
                at(7),
            );
            (_mm512_unpacklo_pd(even, odd), _mm512_unpackhi_pd(even, odd))
        }
    }
    const WINDOW: bool = true;
    #[inline]
    #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
    unsafe fn window_index(idx: Self::I, origin: u32) -> Self::W {
        _mm512_cvtepu32_epi64(_mm256_sub_epi32(idx, _mm256_set1_epi32(origin as i32)))
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
    unsafe fn window(base: *const f64, w: Self::W) -> Self::F {
        unsafe { _mm512_permutex2var_pd(_mm512_loadu_pd(base), w, _mm512_loadu_pd(base.add(8))) }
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
