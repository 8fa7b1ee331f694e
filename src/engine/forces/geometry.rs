//! The geometry of a chunk of eight pairs: where its values come from, the
//! separation through the periodic images, the distance and overlap, and the
//! Hamaker attraction (which needs only the distance).

use super::coefficients::LaneCoefficients;
use super::pipeline::Ring;
use crate::engine::lanes::{Lanes, WIDTH};

/// Raw views of the kernel's inputs and history. `compute_on` checked every
/// length and every index against the particle count.
pub(super) struct Sources {
    pub x: *const f64,
    pub y: *const f64,
    pub vx: *const f64,
    pub vy: *const f64,
    pub omega: *const f64,
    /// (x, y, v_x, v_y) of every particle, records of four ([`super::pipeline::Packed`]).
    pub packed: *const f64,
    /// The near list: i, j, the images of j, and the history (ξ, bond state, θ_r).
    pub i: *const u32,
    pub j: *const u32,
    pub image_x: *const f64,
    pub image_y: *const f64,
    pub tangential: *mut f64,
    pub bond: *mut u8,
    pub rotation: *mut f64,
    /// Particles.
    pub particles: usize,
    /// Whether the near / far list runs in ascending i (see [`ISide`]).
    pub near_ascending: bool,
    pub far_ascending: bool,
}

/// Where a chunk's i-side values come from. The lists run in ascending i
/// (the neighbour search builds them so; the kernel checks it), so the i of
/// eight consecutive pairs usually lie within sixteen particles: on lanes
/// where that is cheaper ([`Lanes::WINDOW`]) they are then read as a window
/// (two loads and a permute) in place of a gather; elsewhere (x, y) and
/// (v_x, v_y) come in pairs from the packed records. The same values either
/// way, so the same bits.
#[derive(Clone, Copy)]
pub(super) struct ISide<L: Lanes> {
    ii: L::I,
    /// The window's first particle and the indices relative to it.
    window: Option<(usize, L::W)>,
}

impl<L: Lanes> ISide<L> {
    /// The i-side of the chunk at `q0` of a list (`pi`, ascending if
    /// `ascending`) whose indices in lanes are `ii`.
    #[inline(always)]
    pub unsafe fn new<const FULL: bool>(
        pi: *const u32,
        q0: usize,
        ii: L::I,
        ascending: bool,
        particles: usize,
    ) -> Self {
        let mut window = None;
        if L::WINDOW && FULL && ascending {
            let (first, last) = unsafe { (*pi.add(q0), *pi.add(q0 + WIDTH - 1)) };
            if last.wrapping_sub(first) < 16 && first as usize + 16 <= particles {
                window = Some((first as usize, unsafe { L::window_index(ii, first) }));
            }
        }
        ISide { ii, window }
    }

    /// `(a[i], b[i])` in every lane, from the arrays `a` and `b` or from the
    /// packed records at `packed` (the pair of `a` and `b` there).
    #[inline(always)]
    pub unsafe fn fetch_pair(
        &self,
        (a, b): (*const f64, *const f64),
        packed: *const f64,
    ) -> (L::F, L::F) {
        unsafe {
            match self.window {
                Some((first, w)) => (L::window(a.add(first), w), L::window(b.add(first), w)),
                None => L::gather_pair(packed, self.ii),
            }
        }
    }

    /// `base[i]` in every lane.
    #[inline(always)]
    pub unsafe fn fetch(&self, base: *const f64) -> L::F {
        unsafe {
            match self.window {
                Some((first, w)) => L::window(base.add(first), w),
                None => L::gather(base, self.ii),
            }
        }
    }
}

/// The pair indices of lanes `q0 .. q0 + n` (zero beyond `n` when not `FULL`).
#[inline(always)]
pub(super) unsafe fn indices<L: Lanes, const FULL: bool>(
    pi: *const u32,
    pj: *const u32,
    q0: usize,
    n: usize,
) -> (L::I, L::I) {
    unsafe {
        if FULL {
            (L::load_index(pi.add(q0)), L::load_index(pj.add(q0)))
        } else {
            (
                L::load_index_n(pi.add(q0), n),
                L::load_index_n(pj.add(q0), n),
            )
        }
    }
}

/// `m` in the lanes that hold pairs: all eight when `FULL`, else the first `n`.
#[inline(always)]
pub(super) unsafe fn valid<L: Lanes, const FULL: bool>(m: L::M, n: usize) -> L::M {
    if FULL {
        m
    } else {
        unsafe { L::and(m, L::mask(crate::engine::lanes::tail(n))) }
    }
}

/// Loads `n` lanes at `ptr` (all eight when `FULL`).
#[inline(always)]
pub(super) unsafe fn load<L: Lanes, const FULL: bool>(ptr: *const f64, n: usize) -> L::F {
    unsafe {
        if FULL {
            L::load(ptr)
        } else {
            L::load_n(ptr, n)
        }
    }
}

/// Stores `n` lanes at `ptr` (all eight when `FULL`).
#[inline(always)]
pub(super) unsafe fn store<L: Lanes, const FULL: bool>(ptr: *mut f64, v: L::F, n: usize) {
    unsafe {
        if FULL {
            L::store(ptr, v)
        } else {
            L::store_n(ptr, v, n)
        }
    }
}

/// x_j − x_i + k L and y likewise for the pairs `ii`, `jj` with image counts
/// at `image_x`, `image_y` (lanes `q0 ..`), and r².
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn separation<L: Lanes, const FULL: bool>(
    coef: &LaneCoefficients<L>,
    src: &Sources,
    (ii, jj): (ISide<L>, L::I),
    image_x: *const f64,
    image_y: *const f64,
    q0: usize,
    n: usize,
) -> (L::F, L::F, L::F) {
    unsafe {
        let (xj, yj) = L::gather_pair(src.packed, jj);
        let (xi, yi) = ii.fetch_pair((src.x, src.y), src.packed);
        let dx = L::fma(
            load::<L, FULL>(image_x.add(q0), n),
            coef.side,
            L::sub(xj, xi),
        );
        let dy = L::fma(
            load::<L, FULL>(image_y.add(q0), n),
            coef.side,
            L::sub(yj, yi),
        );
        (dx, dy, L::fma(dx, dx, L::mul(dy, dy)))
    }
}

/// Geometry of the eight pairs `q0 .. q0 + n` of the near list (n < 8 only
/// for the last chunk, `FULL` = false) into the ring at `slot`.
#[inline(always)]
pub(super) unsafe fn geometry<L: Lanes, const H: bool, const FULL: bool>(
    coef: &LaneCoefficients<L>,
    src: &Sources,
    q0: usize,
    n: usize,
    ring: &mut Ring<L>,
    slot: usize,
) {
    unsafe {
        // x_j − x_i + k L, r, overlap h = 1 − r.
        let (ii, jj) = indices::<L, FULL>(src.i, src.j, q0, n);
        let ii = ISide::<L>::new::<FULL>(src.i, q0, ii, src.near_ascending, src.particles);
        let (dx, dy, r2) =
            separation::<L, FULL>(coef, src, (ii, jj), src.image_x, src.image_y, q0, n);
        let in_range = valid::<L, FULL>(L::lt(r2, coef.cutoff2), n);
        let r = L::sqrt(r2);
        let h = L::sub(coef.one, r);
        let touching = L::and(L::gt(h, coef.zero), in_range);
        let (inv_r, attraction) = if H {
            hamaker::<L>(coef, r)
        } else {
            (L::div(coef.one, r), coef.zero)
        };
        // √h where touching (h > 0), 0 elsewhere.
        let sqrt_h = L::keep(touching, L::sqrt(h));
        L::store(ring.dx.as_mut_ptr().add(slot), dx);
        L::store(ring.dy.as_mut_ptr().add(slot), dy);
        L::store(ring.r.as_mut_ptr().add(slot), r);
        L::store(ring.inv_r.as_mut_ptr().add(slot), inv_r);
        L::store(ring.h.as_mut_ptr().add(slot), h);
        L::store(ring.sqrt_h.as_mut_ptr().add(slot), sqrt_h);
        L::store(ring.attraction.as_mut_ptr().add(slot), attraction);
        ring.in_range[slot / WIDTH] = in_range;
        ring.touching[slot / WIDTH] = touching;
    }
}

/// 1/r and the attraction f_a at centre distance r (`Hamaker::force`, rounded
/// differently in the last bits) with one division: with D = 6 r_c³ (r_c² − 1)², r_c = max(r, d + δ₀)
/// and q = 1/(r D), 1/r = D q and f_a = A_H r q − shift (0 beyond the cutoff).
#[inline(always)]
pub(super) unsafe fn hamaker<L: Lanes>(coef: &LaneCoefficients<L>, r: L::F) -> (L::F, L::F) {
    unsafe {
        let apart = L::gt(r, coef.hamaker_min_distance);
        // Closer than d + δ₀ (every touching pair) D is that of d + δ₀: the
        // same operations on the same value, done once per step.
        let den = if L::none(apart) {
            coef.hamaker_denominator_at_min
        } else {
            hamaker_denominator::<L>(L::select(apart, r, coef.hamaker_min_distance))
        };
        let q = L::div(coef.one, L::mul(r, den));
        let fa = L::keep(
            L::lt(r, coef.hamaker_cutoff),
            L::fms(L::mul(coef.hamaker_constant, r), q, coef.hamaker_shift),
        );
        (L::mul(den, q), fa)
    }
}

/// D = 6 r_c³ (r_c² − 1)² (the one sequence of operations for every lane
/// and for the constant at d + δ₀, so that the two agree bit for bit).
#[inline(always)]
pub(super) unsafe fn hamaker_denominator<L: Lanes>(rc: L::F) -> L::F {
    unsafe {
        let rc2 = L::mul(rc, rc);
        let g = L::sub(rc2, L::splat(1.0));
        L::mul(L::mul(L::mul(L::mul(L::splat(6.0), rc2), rc), g), g)
    }
}
