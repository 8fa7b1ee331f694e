//! The walk over the pair lists: a software pipeline over chunks of eight
//! pairs, and the sum of the pair forces into the particles in list order.

use super::coefficients::{LaneCoefficients, Totals};
use super::geometry::{self, indices, separation, valid, ISide, Sources};
use super::laws::laws;
use super::{Kinematics, Loads, PairStats, Step};
use crate::engine::lanes::{Lanes, WIDTH};
use crate::engine::neighbor::PairList;

/// The pipeline's ring: two chunks of eight pairs, the one whose laws run and
/// the next one, whose geometry is under way.
pub(super) const RING: usize = 2 * WIDTH;

/// What a pair adds to a particle: (f_x, f_y, torque, 0), one 32-byte
/// record, so that the sum into particles is two vector read-modify-writes
/// per pair, not six scalar ones. Each component is summed exactly as a
/// scalar would be (`a − f` is `a + (−f)` in IEEE arithmetic).
#[derive(Clone, Copy, Default)]
#[repr(C, align(32))]
pub(super) struct Record([f64; 4]);

/// What a pair adds without torques: f on j, −f on i (16 bytes).
#[derive(Clone, Copy, Default)]
#[repr(C, align(16))]
pub(super) struct Force([f64; 2]);

/// A particle's (x, y, v_x, v_y), one 32-byte record, so that a lane reads
/// a pair of them with one 16-byte load ([`Lanes::gather_pair`]).
#[derive(Clone, Copy, Default)]
#[repr(C, align(32))]
pub(super) struct Packed([f64; 4]);

/// The per-particle sums of the pair forces, one record per particle, and
/// the packed kinematics the kernel gathers from. The simulation keeps one
/// between steps, so that a step allocates nothing.
#[derive(Clone, Default)]
pub struct ParticleSums {
    sums: Vec<Record>,
    packed: Vec<Packed>,
}

impl std::fmt::Debug for ParticleSums {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ParticleSums({} particles)", self.sums.len())
    }
}

impl ParticleSums {
    /// Zeroed records for the `n` particles of `kin`, and their packed
    /// kinematics (allocating only when `n` grows). Inlined into each
    /// kernel instance, so that the pass runs on its backend's vectors.
    #[inline(always)]
    fn reset(&mut self, kin: &Kinematics) -> (&mut [Record], &[Packed]) {
        let n = kin.x.len();
        self.sums.resize(n, Record::default());
        self.packed.resize(n, Packed::default());
        let (sums, packed) = (&mut self.sums[..n], &mut self.packed[..n]);
        let (x, y, vx, vy) = (&kin.x[..n], &kin.y[..n], &kin.vx[..n], &kin.vy[..n]);
        // One pass: the zeroed sum and the packed kinematics of each particle.
        for k in 0..n {
            sums[k] = Record::default();
            packed[k] = Packed([x[k], y[k], vx[k], vy[k]]);
        }
        (sums, packed)
    }
}

/// Per-pair results of the ring's chunks, in list order: one record per
/// pair, for both particles (the sum subtracts what i gets, so −f is not
/// stored: `a − f` is `a + (−f)` in IEEE arithmetic).
pub(super) struct PairOut {
    /// With torques: (f_x, f_y, τ_j, −τ_i).
    pub record: [Record; RING],
    /// Without: (f_x, f_y).
    pub force: [Force; RING],
}

/// Geometry of the ring's chunks, in list order (the pipeline's first stage).
pub(super) struct Ring<L: Lanes> {
    pub dx: [f64; RING],
    pub dy: [f64; RING],
    pub r: [f64; RING],
    pub inv_r: [f64; RING],
    /// Overlap h = 1 − r.
    pub h: [f64; RING],
    /// √h where touching, else 0.
    pub sqrt_h: [f64; RING],
    /// Hamaker attraction f_a (0 beyond its cutoff or without the law).
    pub attraction: [f64; RING],
    /// In range / touching, a mask per chunk.
    pub in_range: [L::M; RING / WIDTH],
    pub touching: [L::M; RING / WIDTH],
}

/// Whether `v` never decreases (written so that it vectorises).
#[inline(always)]
fn ascending(v: &[u32]) -> bool {
    v.iter()
        .zip(v.iter().skip(1))
        .fold(true, |ok, (a, b)| ok & (a <= b))
}

/// The largest of `v` (0 if empty), written so that it vectorises.
#[inline(always)]
fn largest(v: &[u32]) -> u32 {
    let mut m = [0u32; 16];
    let mut chunks = v.chunks_exact(16);
    for c in &mut chunks {
        for l in 0..16 {
            m[l] = m[l].max(c[l]);
        }
    }
    let tail = chunks.remainder().iter().copied().max().unwrap_or(0);
    m.iter().copied().max().unwrap_or(0).max(tail)
}

/// Every pair force of the lists, summed into `loads`.
///
/// # Panics
/// If a pair names a particle that does not exist (checked before any read).
///
/// # Safety
/// `compute_on`'s checks: every array as long as its list or the particle
/// count; the lanes' CPU features.
#[inline(always)]
pub(super) unsafe fn evaluate<
    L: Lanes,
    const E: bool,
    const V: bool,
    const F: bool,
    const H: bool,
    const B: bool,
>(
    step: &Step,
    kin: &Kinematics,
    pairs: &mut PairList,
    loads: &mut Loads,
) -> PairStats {
    let n = kin.x.len();
    let np = pairs.len();
    // Every index below the particle count, before anything reads by one (a
    // vectorised max in the backend's instruction set).
    let largest = largest(&pairs.i)
        .max(largest(&pairs.j))
        .max(largest(&pairs.far.i))
        .max(largest(&pairs.far.j));
    assert!(
        np + pairs.far.len() == 0 || (largest as usize) < n,
        "pair list names particle {largest}, there are {n}"
    );
    let (sums, packed) = loads.sums.reset(kin);
    let src = Sources {
        x: kin.x.as_ptr(),
        y: kin.y.as_ptr(),
        vx: kin.vx.as_ptr(),
        vy: kin.vy.as_ptr(),
        omega: kin.omega.as_ptr(),
        packed: packed.as_ptr().cast(),
        i: pairs.i.as_ptr(),
        j: pairs.j.as_ptr(),
        image_x: pairs.image_x.as_ptr(),
        image_y: pairs.image_y.as_ptr(),
        tangential: pairs.tangential.as_mut_ptr(),
        bond: pairs.bond.as_mut_ptr(),
        rotation: pairs.rotation.as_mut_ptr(),
        particles: n,
        near_ascending: ascending(&pairs.i),
        far_ascending: ascending(&pairs.far.i),
    };
    let coef = unsafe { LaneCoefficients::<L>::new(step) };
    let mut totals = unsafe { Totals::<L>::new() };
    let mut out = PairOut {
        record: [Record::default(); RING],
        force: [Force::default(); RING],
    };
    let none = unsafe { L::mask(0) };
    let mut ring = Ring::<L> {
        dx: [0.0; RING],
        dy: [0.0; RING],
        r: [0.0; RING],
        inv_r: [0.0; RING],
        h: [0.0; RING],
        sqrt_h: [0.0; RING],
        attraction: [0.0; RING],
        in_range: [none; RING / WIDTH],
        touching: [none; RING / WIDTH],
    };
    let (pi, pj) = (&pairs.i[..np], &pairs.j[..np]);

    // A software pipeline over the chunks of eight pairs: the geometry of
    // chunk c + 1 (gathers, square roots, a division: the divider's work) is
    // issued before the laws of chunk c and the sum of its forces into the
    // particles, so that the divider works while the laws run. Chunks are
    // summed in list order, so the order of every sum is the list's.
    // (One call site per stage and variant: the kernel is instantiated for
    // every law set, and each inlined copy costs compile time.)
    let full = np / WIDTH;
    for c in 0..=full {
        if c < full {
            let slot = (c & 1) * WIDTH;
            unsafe {
                geometry::geometry::<L, H, true>(&coef, &src, c * WIDTH, WIDTH, &mut ring, slot)
            };
        }
        if c > 0 {
            let (q0, slot) = ((c - 1) * WIDTH, ((c - 1) & 1) * WIDTH);
            unsafe {
                laws::<L, E, V, F, H, B, true>(
                    &coef,
                    &src,
                    (q0, WIDTH),
                    &ring,
                    slot,
                    &mut out,
                    &mut totals,
                )
            };
            let (bi, bj) = (&pi[q0..q0 + WIDTH], &pj[q0..q0 + WIDTH]);
            // SAFETY: every index is below the particle count (`compute_on`).
            unsafe { add_chunk::<F, B>(sums, bi, bj, &out, 0) };
        }
    }
    let q0 = full * WIDTH;
    if q0 < np {
        let m = np - q0;
        unsafe { geometry::geometry::<L, H, false>(&coef, &src, q0, m, &mut ring, 0) };
        unsafe {
            laws::<L, E, V, F, H, B, false>(&coef, &src, (q0, m), &ring, 0, &mut out, &mut totals)
        };
        // SAFETY: as above.
        unsafe { add_chunk::<F, B>(sums, &pi[q0..np], &pj[q0..np], &out, 0) };
    }
    // The far pairs: the attraction only, in a pipeline of three stages
    // (see [`FarRing`]): in each round the separation and distance of chunk
    // c, the attraction of chunk c − 1 and the sum of chunk c − 2, so that
    // no stage waits on the one before it in the same round.
    if H {
        let nf = pairs.far.len();
        let f = &pairs.far;
        let (fi, fj) = (&f.i[..nf], &f.j[..nf]);
        let lists = (fi, fj, &f.image_x[..nf], &f.image_y[..nf]);
        let mut far = FarRing::<L> {
            dx: [0.0; RING],
            dy: [0.0; RING],
            r: [0.0; RING],
            in_range: [none; RING / WIDTH],
        };
        let full = nf / WIDTH;
        for c in 0..full + 2 {
            if c < full {
                let slot = (c & 1) * WIDTH;
                unsafe {
                    far_distance::<L, true>(&coef, &src, lists, (c * WIDTH, WIDTH), &mut far, slot)
                };
            }
            if c >= 1 && c <= full {
                let slot = ((c - 1) & 1) * WIDTH;
                unsafe { far_attraction::<L>(&coef, &far, slot, &mut out, slot, &mut totals) };
            }
            if c >= 2 {
                let (q0, slot) = ((c - 2) * WIDTH, (c & 1) * WIDTH);
                let (bi, bj) = (&fi[q0..q0 + WIDTH], &fj[q0..q0 + WIDTH]);
                // SAFETY: every index is below the particle count (above).
                unsafe { add_chunk::<false, false>(sums, bi, bj, &out, slot) };
            }
        }
        let q0 = full * WIDTH;
        if q0 < nf {
            let m = nf - q0;
            unsafe {
                far_distance::<L, false>(&coef, &src, lists, (q0, m), &mut far, 0);
                far_attraction::<L>(&coef, &far, 0, &mut out, 0, &mut totals);
            };
            // SAFETY: as above.
            unsafe { add_chunk::<false, false>(sums, &fi[q0..nf], &fj[q0..nf], &out, 0) };
        }
    }
    for (((s, fx), fy), t) in sums
        .iter()
        .zip(&mut loads.fx[..n])
        .zip(&mut loads.fy[..n])
        .zip(&mut loads.torque[..n])
    {
        (*fx, *fy, *t) = (s.0[0], s.0[1], s.0[2]);
    }
    unsafe { totals.finish(step.pair.history_dt) }
}

/// The far pipeline's ring: separations and distances of two chunks of
/// eight far pairs (its first stage's output, its second stage's input).
/// The far pairs need only the attraction, a chain of a square root, a
/// polynomial and a division per chunk whose latency one chunk cannot hide:
/// with the stages of three chunks in one round, the divider works while
/// the gathers and the sums of the others go on. The operations on each
/// pair are those of one pass, in the same order, so the bits are too.
pub(super) struct FarRing<L: Lanes> {
    dx: [f64; RING],
    dy: [f64; RING],
    r: [f64; RING],
    in_range: [L::M; RING / WIDTH],
}

/// The far pipeline's first stage: separation and distance of the far
/// pairs at `(q0, n)` of the far list, into `far` at `slot`.
#[inline(always)]
#[allow(clippy::type_complexity)]
unsafe fn far_distance<L: Lanes, const FULL: bool>(
    coef: &LaneCoefficients<L>,
    src: &Sources,
    (pi, pj, image_x, image_y): (&[u32], &[u32], &[f64], &[f64]),
    (q0, n): (usize, usize),
    far: &mut FarRing<L>,
    slot: usize,
) {
    unsafe {
        let (ii, jj) = indices::<L, FULL>(pi.as_ptr(), pj.as_ptr(), q0, n);
        let ii = ISide::<L>::new::<FULL>(pi.as_ptr(), q0, ii, src.far_ascending, src.particles);
        let (dx, dy, r2) = separation::<L, FULL>(
            coef,
            src,
            (ii, jj),
            image_x.as_ptr(),
            image_y.as_ptr(),
            q0,
            n,
        );
        far.in_range[slot / WIDTH] = valid::<L, FULL>(L::lt(r2, coef.cutoff2), n);
        L::store(far.dx.as_mut_ptr().add(slot), dx);
        L::store(far.dy.as_mut_ptr().add(slot), dy);
        L::store(far.r.as_mut_ptr().add(slot), L::sqrt(r2));
    }
}

/// The far pipeline's second stage: the attraction of the chunk at `slot`
/// of `far` (far pairs cannot touch), f = −f_a n on j, into `out` at
/// `out_slot`, and its virial.
#[inline(always)]
unsafe fn far_attraction<L: Lanes>(
    coef: &LaneCoefficients<L>,
    far: &FarRing<L>,
    slot: usize,
    out: &mut PairOut,
    out_slot: usize,
    totals: &mut Totals<L>,
) {
    unsafe {
        let dx = L::load(far.dx.as_ptr().add(slot));
        let dy = L::load(far.dy.as_ptr().add(slot));
        let r = L::load(far.r.as_ptr().add(slot));
        let in_range = far.in_range[slot / WIDTH];
        let (inv_r, fa) = geometry::hamaker::<L>(coef, r);
        let f_normal = L::sub(coef.zero, fa);
        let fxj = L::keep(in_range, L::mul(f_normal, L::mul(dx, inv_r)));
        let fyj = L::keep(in_range, L::mul(f_normal, L::mul(dy, inv_r)));
        totals.add_virial(fxj, fyj, dx, dy);
        L::store_pairs(out.force.as_mut_ptr().add(out_slot).cast(), fxj, fyj);
    }
}

/// Add the pair forces of a chunk (`out` from `slot`, pairs `i`, `j`) into
/// the particles' records, in list order: (f, τ_j) on j, (−f, τ_i) on i, as
/// f − f and τ_i − (−τ_i) (the same bits), from `out.record` when the laws
/// make torques (friction or bonds), else f only from `out.force`. The
/// records' fourth component takes what the first three leave over and is
/// never read.
///
/// # Safety
/// Every index of `i` and `j` must be below the length of `sums`.
#[inline(always)]
unsafe fn add_chunk<const F: bool, const B: bool>(
    sums: &mut [Record],
    i: &[u32],
    j: &[u32],
    out: &PairOut,
    slot: usize,
) {
    for q in 0..i.len().min(j.len()).min(WIDTH) {
        let (a, b) = (i[q] as usize, j[q] as usize);
        let r = (slot + q) % RING;
        unsafe {
            if F || B {
                let f = &out.record[r].0;
                let s = &mut sums.get_unchecked_mut(b).0;
                for l in 0..4 {
                    s[l] += f[l];
                }
                let f = [f[0], f[1], f[3], f[2]];
                let s = &mut sums.get_unchecked_mut(a).0;
                for l in 0..4 {
                    s[l] -= f[l];
                }
            } else {
                let f = &out.force[r].0;
                let s = &mut sums.get_unchecked_mut(b).0;
                for l in 0..2 {
                    s[l] += f[l];
                }
                let s = &mut sums.get_unchecked_mut(a).0;
                for l in 0..2 {
                    s[l] -= f[l];
                }
            }
        }
    }
}
