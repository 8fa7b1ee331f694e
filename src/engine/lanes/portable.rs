//! The portable lanes: eight plain f64s, any CPU. A mask is eight words,
//! all ones in a set lane (as a vector comparison leaves it), so that
//! comparisons, selects and mask logic are lanewise bit operations the
//! compiler turns into the target's vector instructions where it has any.

use super::{Lanes, WIDTH};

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
        let mut out = [0u64; WIDTH];
        for l in 0..WIDTH {
            $(let $a = $a[l];)+
            out[l] = 0u64.wrapping_sub(($e) as u64);
        }
        out
    }};
}

unsafe impl Lanes for Portable {
    type F = [f64; WIDTH];
    type I = [u32; WIDTH];
    type W = [u32; WIDTH];
    type M = [u64; WIDTH];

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
        unsafe { super::indices(p) }
    }
    #[inline(always)]
    unsafe fn load_index_n(p: *const u32, n: usize) -> Self::I {
        unsafe { super::indices_n(p, n) }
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
    unsafe fn gather_pair(base: *const f64, idx: Self::I) -> (Self::F, Self::F) {
        let (mut a, mut b) = ([0.0; WIDTH], [0.0; WIDTH]);
        for l in 0..WIDTH {
            let p = unsafe { base.add(4 * idx[l] as usize) };
            (a[l], b[l]) = unsafe { (*p, *p.add(1)) };
        }
        (a, b)
    }
    const WINDOW: bool = false;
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
    unsafe fn lt(a: Self::F, b: Self::F) -> Self::M {
        maskwise!(|a, b| a < b)
    }
    #[inline(always)]
    unsafe fn gt(a: Self::F, b: Self::F) -> Self::M {
        maskwise!(|a, b| a > b)
    }
    #[inline(always)]
    unsafe fn ge(a: Self::F, b: Self::F) -> Self::M {
        maskwise!(|a, b| a >= b)
    }
    #[inline(always)]
    unsafe fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F {
        let mut out = [0.0; WIDTH];
        for l in 0..WIDTH {
            out[l] = f64::from_bits(a[l].to_bits() & m[l] | b[l].to_bits() & !m[l]);
        }
        out
    }
    #[inline(always)]
    unsafe fn keep(m: Self::M, a: Self::F) -> Self::F {
        let mut out = [0.0; WIDTH];
        for l in 0..WIDTH {
            out[l] = f64::from_bits(a[l].to_bits() & m[l]);
        }
        out
    }
    #[inline(always)]
    unsafe fn and(a: Self::M, b: Self::M) -> Self::M {
        std::array::from_fn(|l| a[l] & b[l])
    }
    #[inline(always)]
    unsafe fn or(a: Self::M, b: Self::M) -> Self::M {
        std::array::from_fn(|l| a[l] | b[l])
    }
    #[inline(always)]
    unsafe fn and_not(a: Self::M, b: Self::M) -> Self::M {
        std::array::from_fn(|l| a[l] & !b[l])
    }
    #[inline(always)]
    unsafe fn bits(m: Self::M) -> u8 {
        let mut out = 0u8;
        for (l, &w) in m.iter().enumerate() {
            out |= ((w >> 63) as u8) << l;
        }
        out
    }
    #[inline(always)]
    unsafe fn mask(bits: u8) -> Self::M {
        std::array::from_fn(|l| 0u64.wrapping_sub(u64::from(bits >> l & 1)))
    }
    #[inline(always)]
    unsafe fn none(m: Self::M) -> bool {
        m.iter().fold(0, |a, &w| a | w) == 0
    }
    #[inline(always)]
    unsafe fn count(m: Self::M) -> u32 {
        unsafe { Self::bits(m) }.count_ones()
    }
    #[inline(always)]
    unsafe fn bytes_eq_n(p: *const u8, v: u8, n: usize) -> Self::M {
        let mut out = [0u64; WIDTH];
        for (l, o) in out.iter_mut().enumerate().take(n.min(WIDTH)) {
            *o = 0u64.wrapping_sub(u64::from(unsafe { *p.add(l) } == v));
        }
        out
    }
    #[inline(always)]
    unsafe fn bytes_eq(p: *const u8, v: u8) -> Self::M {
        unsafe { Self::bytes_eq_n(p, v, WIDTH) }
    }
    #[inline(always)]
    unsafe fn store_bytes_n(p: *mut u8, a: Self::M, one: u8, b: Self::M, two: u8, n: usize) {
        for l in 0..n.min(WIDTH) {
            let v = if a[l] != 0 {
                one
            } else if b[l] != 0 {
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
