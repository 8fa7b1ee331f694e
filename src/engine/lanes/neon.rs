//! NEON lanes (aarch64, where Advanced SIMD is baseline): each vector of
//! eight f64 is four `float64x2_t` quarters, and so is a mask (all ones in
//! a set lane, as a comparison leaves it); masks become bits only to be
//! counted or stored.
//!
//! `vfmaq_f64` is the fused a b + c, rounded once; `max` is a comparison
//! and a select (`vmaxq_f64` would return NaN for a NaN operand and +0 for
//! ±0, not the second operand as `vmaxpd` does).

use super::{tail, Lanes, WIDTH};
use std::arch::aarch64::*;

/// NEON lanes.
#[derive(Clone, Copy, Debug)]
pub struct Neon;

/// Eight f64 lanes as four 128-bit quarters.
#[derive(Clone, Copy, Debug)]
pub struct F4([float64x2_t; 4]);

/// A mask of eight lanes as four 128-bit quarters, all ones in a set lane.
#[derive(Clone, Copy, Debug)]
pub struct M4([uint64x2_t; 4]);

/// Lane masks of a bit pair: entry k has all ones in lane l with bit l of k set.
static PAIR: [[u64; 2]; 4] = [[0, 0], [u64::MAX, 0], [0, u64::MAX], [u64::MAX, u64::MAX]];

/// The quarters' lane masks of `m`.
#[inline(always)]
fn expand(m: u8) -> [uint64x2_t; 4] {
    // SAFETY: every index is below 4; NEON is baseline.
    unsafe { [0, 1, 2, 3].map(|q| vld1q_u64(PAIR[usize::from(m >> (2 * q) & 3)].as_ptr())) }
}

/// Bits of four lane masks (all ones or zero per lane).
#[inline(always)]
fn bits(m: [uint64x2_t; 4]) -> u8 {
    // SAFETY: NEON is baseline.
    unsafe {
        let weight = vld1q_u64([1u64, 2].as_ptr());
        let mut out = 0u64;
        for (q, v) in m.iter().enumerate() {
            out |= vaddvq_u64(vandq_u64(*v, weight)) << (2 * q);
        }
        out as u8
    }
}

macro_rules! quarters {
    (|$($a:ident),+| $e:expr) => {{
        let mut out = [vdupq_n_f64(0.0); 4];
        for q in 0..4 {
            $(let $a = $a.0[q];)+
            out[q] = $e;
        }
        F4(out)
    }};
}

/// A mask from the quarters of two vectors (or masks).
macro_rules! quarter_masks {
    (|$a:ident, $b:ident| $e:expr) => {{
        let mut m = [vdupq_n_u64(0); 4];
        for q in 0..4 {
            let ($a, $b) = ($a.0[q], $b.0[q]);
            m[q] = $e;
        }
        M4(m)
    }};
}

unsafe impl Lanes for Neon {
    type F = F4;
    type I = [u32; WIDTH];
    type W = [u32; WIDTH];
    type M = M4;

    #[inline(always)]
    unsafe fn splat(x: f64) -> Self::F {
        unsafe { F4([vdupq_n_f64(x); 4]) }
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self::F {
        unsafe { F4([0, 1, 2, 3].map(|q| vld1q_f64(p.add(2 * q)))) }
    }
    #[inline(always)]
    unsafe fn load_n(p: *const f64, n: usize) -> Self::F {
        let mut a = [0.0; WIDTH];
        for (l, o) in a.iter_mut().enumerate().take(n) {
            *o = unsafe { *p.add(l) };
        }
        unsafe { Self::load(a.as_ptr()) }
    }
    #[inline(always)]
    unsafe fn store(p: *mut f64, v: Self::F) {
        for q in 0..4 {
            unsafe { vst1q_f64(p.add(2 * q), v.0[q]) };
        }
    }
    #[inline(always)]
    unsafe fn store_n(p: *mut f64, v: Self::F, n: usize) {
        let a = unsafe { Self::to_array(v) };
        for (l, &x) in a.iter().enumerate().take(n) {
            unsafe { *p.add(l) = x };
        }
    }
    #[inline(always)]
    unsafe fn load_index(p: *const u32) -> Self::I {
        unsafe { super::indices(p) }
    }
    #[inline(always)]
    unsafe fn load_index_n(p: *const u32, n: usize) -> Self::I {
        unsafe { super::indices_n(p, n) }
    }
    #[inline(always)]
    unsafe fn gather(base: *const f64, idx: Self::I) -> Self::F {
        unsafe {
            F4([0, 1, 2, 3].map(|q| {
                let lo = vld1q_dup_f64(base.add(idx[2 * q] as usize));
                vld1q_lane_f64::<1>(base.add(idx[2 * q + 1] as usize), lo)
            }))
        }
    }
    #[inline(always)]
    unsafe fn gather_pair(base: *const f64, idx: Self::I) -> (Self::F, Self::F) {
        unsafe {
            let at = |l: usize| vld1q_f64(base.add(4 * idx[l] as usize));
            let (mut a, mut b) = ([vdupq_n_f64(0.0); 4], [vdupq_n_f64(0.0); 4]);
            for q in 0..4 {
                let (even, odd) = (at(2 * q), at(2 * q + 1));
                (a[q], b[q]) = (vzip1q_f64(even, odd), vzip2q_f64(even, odd));
            }
            (F4(a), F4(b))
        }
    }
    const WINDOW: bool = false;
    #[inline(always)]
    unsafe fn window_index(idx: Self::I, origin: u32) -> Self::W {
        idx.map(|i| i.wrapping_sub(origin) % 16)
    }
    #[inline(always)]
    unsafe fn window(base: *const f64, w: Self::W) -> Self::F {
        unsafe { Self::gather(base, w) }
    }
    #[inline(always)]
    unsafe fn add(a: Self::F, b: Self::F) -> Self::F {
        unsafe { quarters!(|a, b| vaddq_f64(a, b)) }
    }
    #[inline(always)]
    unsafe fn sub(a: Self::F, b: Self::F) -> Self::F {
        unsafe { quarters!(|a, b| vsubq_f64(a, b)) }
    }
    #[inline(always)]
    unsafe fn mul(a: Self::F, b: Self::F) -> Self::F {
        unsafe { quarters!(|a, b| vmulq_f64(a, b)) }
    }
    #[inline(always)]
    unsafe fn div(a: Self::F, b: Self::F) -> Self::F {
        unsafe { quarters!(|a, b| vdivq_f64(a, b)) }
    }
    #[inline(always)]
    unsafe fn fma(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        // vfmaq_f64(c, a, b) = c + a b, rounded once.
        unsafe { quarters!(|a, b, c| vfmaq_f64(c, a, b)) }
    }
    #[inline(always)]
    unsafe fn fms(a: Self::F, b: Self::F, c: Self::F) -> Self::F {
        // −c + a b, rounded once (the negation is exact).
        unsafe { quarters!(|a, b, c| vfmaq_f64(vnegq_f64(c), a, b)) }
    }
    #[inline(always)]
    unsafe fn sqrt(a: Self::F) -> Self::F {
        unsafe { quarters!(|a| vsqrtq_f64(a)) }
    }
    #[inline(always)]
    unsafe fn max(a: Self::F, b: Self::F) -> Self::F {
        unsafe { quarters!(|a, b| vbslq_f64(vcgtq_f64(a, b), a, b)) }
    }
    #[inline(always)]
    unsafe fn abs(a: Self::F) -> Self::F {
        unsafe { quarters!(|a| vabsq_f64(a)) }
    }
    #[inline(always)]
    unsafe fn neg(a: Self::F) -> Self::F {
        unsafe { quarters!(|a| vnegq_f64(a)) }
    }
    #[inline(always)]
    unsafe fn copysign(mag: Self::F, sign: Self::F) -> Self::F {
        unsafe {
            let bit = vdupq_n_u64(1 << 63);
            quarters!(|mag, sign| vbslq_f64(bit, sign, mag))
        }
    }
    #[inline(always)]
    unsafe fn lt(a: Self::F, b: Self::F) -> Self::M {
        unsafe { quarter_masks!(|a, b| vcltq_f64(a, b)) }
    }
    #[inline(always)]
    unsafe fn gt(a: Self::F, b: Self::F) -> Self::M {
        unsafe { quarter_masks!(|a, b| vcgtq_f64(a, b)) }
    }
    #[inline(always)]
    unsafe fn ge(a: Self::F, b: Self::F) -> Self::M {
        unsafe { quarter_masks!(|a, b| vcgeq_f64(a, b)) }
    }
    #[inline(always)]
    unsafe fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F {
        F4(std::array::from_fn(|q| unsafe {
            vbslq_f64(m.0[q], a.0[q], b.0[q])
        }))
    }
    #[inline(always)]
    unsafe fn keep(m: Self::M, a: Self::F) -> Self::F {
        F4(std::array::from_fn(|q| unsafe {
            vreinterpretq_f64_u64(vandq_u64(m.0[q], vreinterpretq_u64_f64(a.0[q])))
        }))
    }
    #[inline(always)]
    unsafe fn and(a: Self::M, b: Self::M) -> Self::M {
        unsafe { quarter_masks!(|a, b| vandq_u64(a, b)) }
    }
    #[inline(always)]
    unsafe fn or(a: Self::M, b: Self::M) -> Self::M {
        unsafe { quarter_masks!(|a, b| vorrq_u64(a, b)) }
    }
    #[inline(always)]
    unsafe fn and_not(a: Self::M, b: Self::M) -> Self::M {
        // vbicq_u64(a, b) = a ∧ ¬b.
        unsafe { quarter_masks!(|a, b| vbicq_u64(a, b)) }
    }
    #[inline(always)]
    unsafe fn bits(m: Self::M) -> u8 {
        bits(m.0)
    }
    #[inline(always)]
    unsafe fn mask(bits: u8) -> Self::M {
        M4(expand(bits))
    }
    #[inline(always)]
    unsafe fn none(m: Self::M) -> bool {
        unsafe {
            let any = vorrq_u64(vorrq_u64(m.0[0], m.0[1]), vorrq_u64(m.0[2], m.0[3]));
            vmaxvq_u32(vreinterpretq_u32_u64(any)) == 0
        }
    }
    #[inline(always)]
    unsafe fn count(m: Self::M) -> u32 {
        bits(m.0).count_ones()
    }
    #[inline(always)]
    unsafe fn bytes_eq_n(p: *const u8, v: u8, n: usize) -> Self::M {
        let mut out = 0u8;
        for l in 0..n.min(WIDTH) {
            out |= ((unsafe { *p.add(l) } == v) as u8) << l;
        }
        M4(expand(out & tail(n)))
    }
    #[inline(always)]
    unsafe fn bytes_eq(p: *const u8, v: u8) -> Self::M {
        unsafe {
            // 0xff per equal byte, sign-extended to the 64-bit lanes.
            let eq = vreinterpret_s8_u8(vceq_u8(vld1_u8(p), vdup_n_u8(v)));
            let h = vmovl_s8(eq);
            let (lo, hi) = (vmovl_s16(vget_low_s16(h)), vmovl_s16(vget_high_s16(h)));
            let w = |x: int32x2_t| vreinterpretq_u64_s64(vmovl_s32(x));
            M4([
                w(vget_low_s32(lo)),
                w(vget_high_s32(lo)),
                w(vget_low_s32(hi)),
                w(vget_high_s32(hi)),
            ])
        }
    }
    #[inline(always)]
    unsafe fn store_bytes_n(p: *mut u8, a: Self::M, one: u8, b: Self::M, two: u8, n: usize) {
        let (a, b) = (bits(a.0), bits(b.0));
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
        // Lanes 2q and 2q + 1 of each: (a, b) and (c, d) zipped by lane.
        for q in 0..4 {
            unsafe {
                let r = p.add(8 * q);
                vst1q_f64(r, vzip1q_f64(a.0[q], b.0[q]));
                vst1q_f64(r.add(2), vzip1q_f64(c.0[q], d.0[q]));
                vst1q_f64(r.add(4), vzip2q_f64(a.0[q], b.0[q]));
                vst1q_f64(r.add(6), vzip2q_f64(c.0[q], d.0[q]));
            }
        }
    }
    #[inline(always)]
    unsafe fn store_pairs(p: *mut f64, a: Self::F, b: Self::F) {
        for q in 0..4 {
            unsafe {
                let r = p.add(4 * q);
                vst1q_f64(r, vzip1q_f64(a.0[q], b.0[q]));
                vst1q_f64(r.add(2), vzip2q_f64(a.0[q], b.0[q]));
            }
        }
    }
    #[inline(always)]
    unsafe fn to_array(v: Self::F) -> [f64; WIDTH] {
        let mut out = [0.0; WIDTH];
        unsafe { Self::store(out.as_mut_ptr(), v) };
        out
    }
}
