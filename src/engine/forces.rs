//! The pair-force kernel: every law of MODEL.md §2 over the Verlet list, the
//! virial stress and the contact statistics of one step.
//!
//! The kernel is generic over five `const bool`s, one per law, and
//! [`compute`] dispatches once per step to the instance for the scene's laws:
//! a law that is off is compiled out, not skipped by a branch per pair. It is
//! also generic over the [`Lanes`] that run it: eight pairs at a time, on
//! AVX-512 where the CPU has it, with the same bits on the portable lanes.
//!
//! Every pair is evaluated branch-free, its laws selected by masks (touching,
//! bonded, sliding, in range). The list is walked as a software pipeline over
//! chunks of eight pairs: the geometry of the next chunk (the divider's work)
//! is issued before the laws of this one, whose pair forces are then summed
//! into the particles in list order, as 32-byte records, so that the sum
//! order, and hence every bit of the result, does not depend on the lanes.

use super::contact::bond::state as bond_state;
use super::contact::Coefficients;
use super::lanes::{self, Backend, Lanes, Portable, WIDTH};
use super::neighbor::PairList;

/// Read-only per-particle inputs of the kernel.
pub struct Kinematics<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub vx: &'a [f64],
    pub vy: &'a [f64],
    pub omega: &'a [f64],
}

/// Per-particle outputs of the kernel (overwritten, not accumulated).
pub struct Loads<'a> {
    pub fx: &'a mut [f64],
    pub fy: &'a mut [f64],
    pub torque: &'a mut [f64],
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
    if backend == Backend::Avx512 {
        assert!(
            Backend::detect() == Backend::Avx512,
            "AVX-512 backend asked for on a CPU without it"
        );
    }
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
        // SAFETY: sizes and indices were checked by `compute_on`, and the
        // FMA instance runs only on a CPU that has FMA.
        Backend::Portable => unsafe {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("fma") {
                return kernel_portable_fma::<E, V, F, H, B>(step, kin, pairs, loads);
            }
            // Without FMA in hardware `mul_add` is a correctly rounded
            // library call: the same bits, slowly.
            kernel::<Portable, E, V, F, H, B>(step, kin, pairs, loads)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above, and `compute_on` checked that the CPU has AVX-512.
        Backend::Avx512 => unsafe { kernel_avx512::<E, V, F, H, B>(step, kin, pairs, loads) },
        #[cfg(not(target_arch = "x86_64"))]
        Backend::Avx512 => unreachable!("no AVX-512 off x86_64"),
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
            unsafe { kernel::<$lanes, E, V, F, H, B>(step, kin, pairs, loads) }
        }
    };
}

kernel_with!(
    /// The AVX-512 lanes.
    kernel_avx512,
    lanes::Avx512,
    "avx512f,avx512vl,avx512bw,avx512dq"
);
kernel_with!(
    /// The portable lanes with the CPU's fused multiply-add (every x86-64
    /// since 2013), which the kernel's `a b + c` need to be fast off AVX-512.
    kernel_portable_fma,
    Portable,
    "fma"
);

/// The pipeline's ring: two chunks of eight pairs, the one whose laws run and
/// the next one, whose geometry is under way.
const BLOCK: usize = 2 * WIDTH;

/// What a pair adds to a particle: (f_x, f_y, torque, 0), one 32-byte
/// record, so that the sum into particles is two vector read-modify-writes
/// per pair, not six scalar ones. Each component is summed exactly as a
/// scalar would be (`a − f` is `a + (−f)` in IEEE arithmetic).
#[derive(Clone, Copy, Default)]
#[repr(C, align(32))]
struct Rec([f64; 4]);

/// What a pair adds without torques: f on j, −f on i (16 bytes).
#[derive(Clone, Copy, Default)]
#[repr(C, align(16))]
struct Force([f64; 2]);

/// Per-pair results of the ring's chunks, in list order: one record per
/// pair, for both particles (the sum subtracts what i gets, so −f is not
/// stored: `a − f` is `a + (−f)` in IEEE arithmetic).
struct BlockOut {
    /// With torques: (f_x, f_y, τ_j, −τ_i).
    rec: [Rec; BLOCK],
    /// Without: (f_x, f_y).
    force: [Force; BLOCK],
}

/// Geometry of the ring's chunks, in list order (the pipeline's first stage).
struct Geo {
    dx: [f64; BLOCK],
    dy: [f64; BLOCK],
    r: [f64; BLOCK],
    inv_r: [f64; BLOCK],
    /// Overlap h = 1 − r.
    h: [f64; BLOCK],
    /// √h where touching, else 0.
    sqrt_h: [f64; BLOCK],
    /// Hamaker attraction f_a (0 beyond its cutoff or without the law).
    fa: [f64; BLOCK],
    /// In range / touching, one bit per pair, a byte per chunk.
    in_range: [u8; BLOCK / WIDTH],
    touching: [u8; BLOCK / WIDTH],
}

/// Raw views of the kernel's inputs and history (validated by `compute_on`).
struct Ptrs {
    x: *const f64,
    y: *const f64,
    vx: *const f64,
    vy: *const f64,
    omega: *const f64,
    pi: *const u32,
    pj: *const u32,
    kx: *const f64,
    ky: *const f64,
    xi: *mut f64,
    bond: *mut u8,
    rot: *mut f64,
    /// Particles.
    n: usize,
    /// Whether the near / far list runs in ascending i (see [`ISide`]).
    near_ascending: bool,
    far_ascending: bool,
}

/// Where a chunk's i-side values come from. The lists run in ascending i
/// (the neighbour search builds them so; the kernel checks it), so the i of
/// eight consecutive pairs usually lie within sixteen particles: they are
/// then read as a window (two loads and a permute) in place of a gather.
/// The same values either way, so the same bits.
#[derive(Clone, Copy)]
struct ISide<L: Lanes> {
    ii: L::I,
    /// The window's first particle and the indices relative to it.
    window: Option<(usize, L::W)>,
}

impl<L: Lanes> ISide<L> {
    /// The i-side of the chunk at `q0` of a list (`pi`, ascending if
    /// `ascending`) whose indices in lanes are `ii`.
    #[inline(always)]
    unsafe fn new<const FULL: bool>(
        pi: *const u32,
        q0: usize,
        ii: L::I,
        ascending: bool,
        n: usize,
    ) -> Self {
        let mut window = None;
        if FULL && ascending {
            let (first, last) = unsafe { (*pi.add(q0), *pi.add(q0 + WIDTH - 1)) };
            if last.wrapping_sub(first) < 16 && first as usize + 16 <= n {
                window = Some((first as usize, unsafe { L::window_index(ii, first) }));
            }
        }
        ISide { ii, window }
    }

    /// `base[i]` in every lane.
    #[inline(always)]
    unsafe fn fetch(&self, base: *const f64) -> L::F {
        unsafe {
            match self.window {
                Some((first, w)) => L::window(base.add(first), w),
                None => L::gather(base, self.ii),
            }
        }
    }
}

/// Whether `v` never decreases (written so that it vectorises).
#[inline(always)]
fn ascending(v: &[u32]) -> bool {
    v.iter()
        .zip(v.iter().skip(1))
        .fold(true, |ok, (a, b)| ok & (a <= b))
}

/// The coefficients of a step, one per lane.
struct Consts<L: Lanes> {
    /// Whether unbonded touching pairs bond in this evaluation.
    bonds_form: bool,
    zero: L::F,
    one: L::F,
    half: L::F,
    neg_half: L::F,
    side: L::F,
    cutoff2: L::F,
    strain_rate: L::F,
    dt: L::F,
    // Hertz: K_H, c_H, 2.5 c_H; viscous time A and A k_b.
    k_h: L::F,
    c_h: L::F,
    c_h25: L::F,
    c15: L::F,
    visc: L::F,
    // Hamaker.
    ham_a: L::F,
    ham_min: L::F,
    /// D at d + δ₀.
    ham_den_min: L::F,
    ham_cut: L::F,
    ham_shift: L::F,
    // Mindlin: c_m, μ, the slip displacement μ f_e/(c_m a) = 2μK_H/c_m · h (1 + c_H h).
    c_m: L::F,
    mu: L::F,
    slip: L::F,
    inf: L::F,
    // Bonds.
    neck: L::F,
    neg_kb: L::F,
    visc_kb: L::F,
    flex: L::F,
    pi: L::F,
    two: L::F,
    four: L::F,
    strength: L::F,
}

/// Running sums of the kernel: virial lanes and the largest overlap per lane.
struct Acc<L: Lanes> {
    vxx: L::F,
    vxy: L::F,
    vyx: L::F,
    vyy: L::F,
    max_h: L::F,
    contacts: u32,
    bonds: u32,
    sliding: u32,
}

#[inline(always)]
unsafe fn kernel<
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
    let Step {
        c,
        pair:
            PairStep {
                history_dt: dt,
                strain_rate,
                side,
                bonds_form,
            },
    } = *step;
    let n = kin.x.len();
    // Sums per particle, as records; copied out into `loads` at the end.
    let mut sums = vec![Rec::default(); n];

    let np = pairs.len();
    // The lanes gather by index without bounds checks: every index is checked
    // here (a vectorised max, in the backend's instruction set).
    let largest = largest(&pairs.i)
        .max(largest(&pairs.j))
        .max(largest(&pairs.far.i))
        .max(largest(&pairs.far.j));
    assert!(
        np + pairs.far.len() == 0 || (largest as usize) < n,
        "pair list names particle {largest}, there are {n}"
    );
    let p = Ptrs {
        x: kin.x.as_ptr(),
        y: kin.y.as_ptr(),
        vx: kin.vx.as_ptr(),
        vy: kin.vy.as_ptr(),
        omega: kin.omega.as_ptr(),
        pi: pairs.i.as_ptr(),
        pj: pairs.j.as_ptr(),
        kx: pairs.image_x.as_ptr(),
        ky: pairs.image_y.as_ptr(),
        xi: pairs.tangential.as_mut_ptr(),
        bond: pairs.bond.as_mut_ptr(),
        rot: pairs.rotation.as_mut_ptr(),
        n,
        near_ascending: ascending(&pairs.i),
        far_ascending: ascending(&pairs.far.i),
    };
    let s = |v: f64| unsafe { L::splat(v) };
    let hz = c.hertz;
    let visc = c.viscous.time;
    let ml = c.mindlin;
    let hm = c.hamaker;
    let bd = c.bond;
    let k = Consts::<L> {
        bonds_form,
        zero: s(0.0),
        one: s(1.0),
        half: s(0.5),
        neg_half: s(-0.5),
        side: s(side),
        cutoff2: s(c.cutoff * c.cutoff),
        strain_rate: s(strain_rate),
        dt: s(dt),
        k_h: s(hz.stiffness),
        c_h: s(hz.c_h),
        c_h25: s(2.5 * hz.c_h),
        c15: s(1.5),
        visc: s(visc),
        ham_a: s(hm.constant),
        ham_min: s(hm.min_distance),
        ham_den_min: unsafe { hamaker_denominator::<L>(s(hm.min_distance)) },
        ham_cut: s(hm.cutoff),
        ham_shift: s(hm.shift),
        c_m: s(ml.c_m),
        mu: s(ml.mu),
        slip: s(2.0 * ml.mu * hz.stiffness / ml.c_m),
        inf: s(f64::INFINITY),
        neck: s(bd.neck_radius),
        neg_kb: s(-bd.tension_stiffness),
        visc_kb: s(visc * bd.tension_stiffness),
        flex: s(bd.flexure_coefficient),
        pi: s(std::f64::consts::PI),
        two: s(2.0),
        four: s(4.0),
        strength: s(bd.strength),
    };
    let mut acc = Acc::<L> {
        vxx: k.zero,
        vxy: k.zero,
        vyx: k.zero,
        vyy: k.zero,
        max_h: k.zero,
        contacts: 0,
        bonds: 0,
        sliding: 0,
    };
    let mut out = BlockOut {
        rec: [Rec::default(); BLOCK],
        force: [Force::default(); BLOCK],
    };
    let mut geo = Geo {
        dx: [0.0; BLOCK],
        dy: [0.0; BLOCK],
        r: [0.0; BLOCK],
        inv_r: [0.0; BLOCK],
        h: [0.0; BLOCK],
        sqrt_h: [0.0; BLOCK],
        fa: [0.0; BLOCK],
        in_range: [0; BLOCK / WIDTH],
        touching: [0; BLOCK / WIDTH],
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
            unsafe { geometry::<L, H, true>(&k, &p, c * WIDTH, WIDTH, &mut geo, (c & 1) * WIDTH) };
        }
        if c > 0 {
            let (q0, o) = ((c - 1) * WIDTH, ((c - 1) & 1) * WIDTH);
            unsafe {
                laws::<L, E, V, F, H, B, true>(&k, &p, q0, WIDTH, &geo, &mut out, o, 0, &mut acc)
            };
            // SAFETY: i, j < n (checked above).
            let (bi, bj) = (&pi[q0..q0 + WIDTH], &pj[q0..q0 + WIDTH]);
            if F || B {
                unsafe { add_chunk::<true>(&mut sums, bi, bj, &out, 0) };
            } else {
                unsafe { add_chunk::<false>(&mut sums, bi, bj, &out, 0) };
            }
        }
    }
    let q0 = full * WIDTH;
    if q0 < np {
        let m = np - q0;
        unsafe { geometry::<L, H, false>(&k, &p, q0, m, &mut geo, 0) };
        unsafe { laws::<L, E, V, F, H, B, false>(&k, &p, q0, m, &geo, &mut out, 0, 0, &mut acc) };
        // SAFETY: as above.
        let (bi, bj) = (&pi[q0..np], &pj[q0..np]);
        if F || B {
            unsafe { add_chunk::<true>(&mut sums, bi, bj, &out, 0) };
        } else {
            unsafe { add_chunk::<false>(&mut sums, bi, bj, &out, 0) };
        }
    }
    // The far pairs: the attraction only, pipelined likewise (the attraction
    // of chunk c + 1 before the sum of chunk c).
    if H {
        let nf = pairs.far.len();
        let f = &pairs.far;
        let (fi, fj) = (&f.i[..nf], &f.j[..nf]);
        let (fkx, fky) = (&f.image_x[..nf], &f.image_y[..nf]);
        let lists = (fi, fj, fkx, fky);
        let full = nf / WIDTH;
        for c in 0..=full {
            if c < full {
                let (q0, o) = (c * WIDTH, (c & 1) * WIDTH);
                unsafe { attraction::<L, true>(&k, &p, lists, q0, WIDTH, &mut out, o, &mut acc) };
            }
            if c > 0 {
                let (q0, o) = ((c - 1) * WIDTH, ((c - 1) & 1) * WIDTH);
                // SAFETY: as above.
                let (bi, bj) = (&fi[q0..q0 + WIDTH], &fj[q0..q0 + WIDTH]);
                unsafe { add_chunk::<false>(&mut sums, bi, bj, &out, o) };
            }
        }
        let q0 = full * WIDTH;
        if q0 < nf {
            let m = nf - q0;
            unsafe { attraction::<L, false>(&k, &p, lists, q0, m, &mut out, 0, &mut acc) };
            // SAFETY: as above.
            unsafe { add_chunk::<false>(&mut sums, &fi[q0..nf], &fj[q0..nf], &out, 0) };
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
    let max_overlap = unsafe { L::to_array(acc.max_h) }
        .iter()
        .fold(0.0f64, |a, &b| if b > a { b } else { a });
    unsafe {
        PairStats {
            virial: [
                lanes::sum8(L::to_array(acc.vxx)),
                lanes::sum8(L::to_array(acc.vxy)),
                lanes::sum8(L::to_array(acc.vyx)),
                lanes::sum8(L::to_array(acc.vyy)),
            ],
            contacts: acc.contacts,
            bonds: acc.bonds,
            sliding: acc.sliding,
            max_overlap,
        }
    }
}

/// 1/r and the attraction f_a at centre distance r (`Hamaker::force`, rounded
/// differently in the last bits) with one division: with D = 6 r_c³ (r_c² − 1)², r_c = max(r, d + δ₀)
/// and q = 1/(r D), 1/r = D q and f_a = A_H r q − shift (0 beyond the cutoff).
#[inline(always)]
unsafe fn hamaker<L: Lanes>(k: &Consts<L>, r: L::F) -> (L::F, L::F) {
    unsafe {
        let apart = L::gt(r, k.ham_min);
        // Closer than d + δ₀ (every touching pair) D is that of d + δ₀: the
        // same operations on the same value, done once per step.
        let den = if apart == 0 {
            k.ham_den_min
        } else {
            hamaker_denominator::<L>(L::select(apart, r, k.ham_min))
        };
        let q = L::div(k.one, L::mul(r, den));
        let fa = L::keep(
            L::lt(r, k.ham_cut),
            L::fms(L::mul(k.ham_a, r), q, k.ham_shift),
        );
        (L::mul(den, q), fa)
    }
}

/// D = 6 r_c³ (r_c² − 1)² (the one sequence of operations for every lane
/// and for the constant at d + δ₀, so that the two agree bit for bit).
#[inline(always)]
unsafe fn hamaker_denominator<L: Lanes>(rc: L::F) -> L::F {
    unsafe {
        let rc2 = L::mul(rc, rc);
        let g = L::sub(rc2, L::splat(1.0));
        L::mul(L::mul(L::mul(L::mul(L::splat(6.0), rc2), rc), g), g)
    }
}

/// The pair indices of lanes `q0 .. q0 + n` (zero beyond `n` when not `FULL`).
#[inline(always)]
unsafe fn indices<L: Lanes, const FULL: bool>(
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

/// The mask of the lanes that hold pairs (all eight when `FULL`).
#[inline(always)]
fn valid<const FULL: bool>(n: usize) -> u8 {
    if FULL {
        0xff
    } else {
        ((1u16 << n) - 1) as u8
    }
}

/// x_j − x_i + k L and y likewise for the pairs `ii`, `jj` with image counts
/// at `kx`, `ky` (lanes `q0 ..`), and r².
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn separation<L: Lanes, const FULL: bool>(
    k: &Consts<L>,
    p: &Ptrs,
    (ii, jj): (ISide<L>, L::I),
    kx: *const f64,
    ky: *const f64,
    q0: usize,
    n: usize,
) -> (L::F, L::F, L::F) {
    unsafe {
        let ld = |ptr: *const f64| {
            if FULL {
                L::load(ptr)
            } else {
                L::load_n(ptr, n)
            }
        };
        let dx = L::fma(
            ld(kx.add(q0)),
            k.side,
            L::sub(L::gather(p.x, jj), ii.fetch(p.x)),
        );
        let dy = L::fma(
            ld(ky.add(q0)),
            k.side,
            L::sub(L::gather(p.y, jj), ii.fetch(p.y)),
        );
        (dx, dy, L::fma(dx, dx, L::mul(dy, dy)))
    }
}

/// The attraction of eight far pairs `q0 .. q0 + n` (they cannot touch):
/// f = −f_a n on j, into `out[o ..]`.
#[inline(always)]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
unsafe fn attraction<L: Lanes, const FULL: bool>(
    k: &Consts<L>,
    p: &Ptrs,
    (pi, pj, kx, ky): (&[u32], &[u32], &[f64], &[f64]),
    q0: usize,
    n: usize,
    out: &mut BlockOut,
    o: usize,
    acc: &mut Acc<L>,
) {
    unsafe {
        let (ii, jj) = indices::<L, FULL>(pi.as_ptr(), pj.as_ptr(), q0, n);
        let ii = ISide::<L>::new::<FULL>(pi.as_ptr(), q0, ii, p.far_ascending, p.n);
        let (dx, dy, r2) = separation::<L, FULL>(k, p, (ii, jj), kx.as_ptr(), ky.as_ptr(), q0, n);
        let in_range = L::lt(r2, k.cutoff2) & valid::<FULL>(n);
        let r = L::sqrt(r2);
        let (inv_r, fa) = hamaker::<L>(k, r);
        let f_normal = L::sub(k.zero, fa);
        let fxj = L::keep(in_range, L::mul(f_normal, L::mul(dx, inv_r)));
        let fyj = L::keep(in_range, L::mul(f_normal, L::mul(dy, inv_r)));
        acc.vxx = L::fma(fxj, dx, acc.vxx);
        acc.vxy = L::fma(fxj, dy, acc.vxy);
        acc.vyx = L::fma(fyj, dx, acc.vyx);
        acc.vyy = L::fma(fyj, dy, acc.vyy);
        L::store_pairs(out.force.as_mut_ptr().add(o).cast(), fxj, fyj);
    }
}

/// Add the pair forces of a chunk (`out[o ..]`, pairs `i`, `j`) into the
/// particles' records, in list order: (f, τ_j) on j, (−f, τ_i) on i, as
/// f − f and τ_i − (−τ_i) (the same bits), from `out.rec` when `TORQUE`,
/// else f only from `out.force`. The records' fourth component takes what
/// the first three leave over and is never read.
///
/// # Safety
/// Every index of `i` and `j` must be below the length of `sums`.
#[inline(always)]
unsafe fn add_chunk<const TORQUE: bool>(
    sums: &mut [Rec],
    i: &[u32],
    j: &[u32],
    out: &BlockOut,
    o: usize,
) {
    for q in 0..i.len().min(j.len()).min(WIDTH) {
        let (a, b) = (i[q] as usize, j[q] as usize);
        let r = (o + q) % BLOCK;
        unsafe {
            if TORQUE {
                let f = &out.rec[r].0;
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

/// Geometry of the eight pairs `q0 .. q0 + n` of the list (n < 8 only for
/// the last chunk, `FULL` = false) into `geo[o ..]`.
#[inline(always)]
unsafe fn geometry<L: Lanes, const H: bool, const FULL: bool>(
    k: &Consts<L>,
    p: &Ptrs,
    q0: usize,
    n: usize,
    geo: &mut Geo,
    o: usize,
) {
    unsafe {
        // x_j − x_i + k L, r, overlap h = 1 − r.
        let (ii, jj) = indices::<L, FULL>(p.pi, p.pj, q0, n);
        let ii = ISide::<L>::new::<FULL>(p.pi, q0, ii, p.near_ascending, p.n);
        let (dx, dy, r2) = separation::<L, FULL>(k, p, (ii, jj), p.kx, p.ky, q0, n);
        let in_range = L::lt(r2, k.cutoff2) & valid::<FULL>(n);
        let r = L::sqrt(r2);
        let h = L::sub(k.one, r);
        let touching = L::gt(h, k.zero) & in_range;
        let (inv_r, fa) = if H {
            hamaker::<L>(k, r)
        } else {
            (L::div(k.one, r), k.zero)
        };
        // √h where touching (h > 0), 0 elsewhere.
        let sqrt_h = L::keep(touching, L::sqrt(h));
        L::store(geo.dx.as_mut_ptr().add(o), dx);
        L::store(geo.dy.as_mut_ptr().add(o), dy);
        L::store(geo.r.as_mut_ptr().add(o), r);
        L::store(geo.inv_r.as_mut_ptr().add(o), inv_r);
        L::store(geo.h.as_mut_ptr().add(o), h);
        L::store(geo.sqrt_h.as_mut_ptr().add(o), sqrt_h);
        L::store(geo.fa.as_mut_ptr().add(o), fa);
        geo.in_range[o / WIDTH] = in_range;
        geo.touching[o / WIDTH] = touching;
    }
}

/// Every law of MODEL.md §2 for the eight pairs `q0 .. q0 + n` of the list,
/// branch-free, in the order of `contact/mod.rs`, from their geometry
/// `geo[o ..]`; the pair forces go to `out[o ..]`, the history back to the list.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn laws<
    L: Lanes,
    const E: bool,
    const V: bool,
    const F: bool,
    const H: bool,
    const B: bool,
    const FULL: bool,
>(
    k: &Consts<L>,
    p: &Ptrs,
    q0: usize,
    n: usize,
    geo: &Geo,
    out: &mut BlockOut,
    o: usize,
    oo: usize,
    acc: &mut Acc<L>,
) {
    unsafe {
        let ld = |ptr: *const f64| {
            if FULL {
                L::load(ptr)
            } else {
                L::load_n(ptr, n)
            }
        };
        let st = |ptr: *mut f64, v: L::F| {
            if FULL {
                L::store(ptr, v)
            } else {
                L::store_n(ptr, v, n)
            }
        };
        let (ii, jj) = indices::<L, FULL>(p.pi, p.pj, q0, n);
        let ii = ISide::<L>::new::<FULL>(p.pi, q0, ii, p.near_ascending, p.n);
        let dx = L::load(geo.dx.as_ptr().add(o));
        let dy = L::load(geo.dy.as_ptr().add(o));
        let r = L::load(geo.r.as_ptr().add(o));
        let inv_r = L::load(geo.inv_r.as_ptr().add(o));
        let h = L::load(geo.h.as_ptr().add(o));
        let sqrt_h = L::load(geo.sqrt_h.as_ptr().add(o));
        let attraction = L::load(geo.fa.as_ptr().add(o));
        let in_range = geo.in_range[o / WIDTH];
        let touching = geo.touching[o / WIDTH];
        let nx = L::mul(dx, inv_r);
        let ny = L::mul(dy, inv_r);

        // Classification: touching, bonded (and newly bonded), in contact.
        let (bonded, newly, s_broken) = if B {
            let eq = |v: u8| {
                if FULL {
                    L::bytes_eq(p.bond.add(q0), v)
                } else {
                    L::bytes_eq_n(p.bond.add(q0), v, n)
                }
            };
            let s_free = eq(bond_state::FREE);
            let s_bonded = eq(bond_state::BONDED);
            let s_broken = eq(bond_state::BROKEN);
            let newly = if k.bonds_form {
                (s_free & L::ge(h, k.zero)) & in_range
            } else {
                0
            };
            ((newly | (s_bonded & in_range)), newly, s_broken)
        } else {
            (0, 0, 0)
        };
        let contact = if B { touching | bonded } else { touching };
        acc.contacts += contact.count_ones();
        acc.max_h = L::max(L::keep(touching, h), acc.max_h);

        // Relative velocity and spins (only the laws that use them).
        let (dvx, dvy, om_i, om_j) = if V || F || B {
            let dvx = L::sub(L::gather(p.vx, jj), ii.fetch(p.vx));
            let dvy = L::sub(L::gather(p.vy, jj), ii.fetch(p.vy));
            let (om_i, om_j) = if F || B {
                (ii.fetch(p.omega), L::gather(p.omega, jj))
            } else {
                (k.zero, k.zero)
            };
            (dvx, dvy, om_i, om_j)
        } else {
            (k.zero, k.zero, k.zero, k.zero)
        };
        // Approach rate ḣ = −Δv·n + ε̇ r (the affine part of the compression included).
        let h_rate = if V {
            L::fms(k.strain_rate, r, L::fma(dvx, nx, L::mul(dvy, ny)))
        } else {
            k.zero
        };

        // Normal force: Hertz (+ viscous partner) when touching, bond tension
        // (+ partner) when bonded and apart, minus the attraction.
        let f_elastic = if E {
            L::keep(
                touching,
                L::mul(L::mul(L::mul(k.k_h, h), sqrt_h), L::fma(k.c_h, h, k.one)),
            )
        } else {
            k.zero
        };
        let mut f_normal = f_elastic;
        if E && V {
            let stiffness = L::mul(L::mul(k.k_h, sqrt_h), L::fma(k.c_h25, h, k.c15));
            f_normal = L::add(
                f_normal,
                L::keep(touching, L::mul(L::mul(k.visc, stiffness), h_rate)),
            );
        }
        let mut tension = k.zero;
        if B {
            let stretched = bonded & L::lt(h, k.zero);
            tension = L::keep(stretched, L::mul(k.neg_kb, h));
            f_normal = L::sub(f_normal, tension);
            if V {
                f_normal = L::add(f_normal, L::keep(stretched, L::mul(k.visc_kb, h_rate)));
            }
        }
        if H {
            f_normal = L::sub(f_normal, attraction);
        }

        // Contact radius a = (h d)^½/2 and effective neck radius a_e = max(a, a_b).
        let a = L::mul(k.half, sqrt_h);
        let a_e = if B { L::max(a, k.neck) } else { a };

        // Tangential force, linearised Mindlin with the Coulomb cut (bonds do not slide).
        let mut f_t = k.zero;
        if F {
            let xi_rate = L::fma(
                k.neg_half,
                L::add(om_i, om_j),
                L::fms(dvy, nx, L::mul(dvx, ny)),
            );
            let arm = if B { L::select(bonded, a_e, a) } else { a };
            let stiffness = L::mul(k.c_m, arm);
            let mut limit = L::mul(k.mu, f_elastic);
            if B {
                limit = L::select(bonded, k.inf, limit);
            }
            let xi_new = L::fma(xi_rate, k.dt, ld(p.xi.add(q0)));
            let elastic = L::mul(stiffness, xi_new);
            let slide = L::gt(L::abs(elastic), limit);
            acc.sliding += (slide & contact).count_ones();
            // Cut back to |c_m a ξ| = μ f_e: ξ = μ f_e/(c_m a), in closed form.
            let cut = if E {
                L::mul(L::mul(k.slip, h), L::fma(k.c_h, h, k.one))
            } else {
                k.zero
            };
            let stick = if V {
                L::fma(L::mul(stiffness, k.visc), xi_rate, elastic)
            } else {
                elastic
            };
            f_t = L::keep(contact, L::select(slide, L::copysign(limit, xi_new), stick));
            let xi_out = L::keep(contact, L::select(slide, L::copysign(cut, xi_new), xi_new));
            st(p.xi.add(q0), xi_out);
        }

        // Force on j: f_n n − f_t t (t = (−n_y, n_x)); the opposite on i.
        let (fxj, fyj) = if F {
            (
                L::keep(in_range, L::fma(f_normal, nx, L::mul(f_t, ny))),
                L::keep(in_range, L::fms(f_normal, ny, L::mul(f_t, nx))),
            )
        } else {
            (
                L::keep(in_range, L::mul(f_normal, nx)),
                L::keep(in_range, L::mul(f_normal, ny)),
            )
        };
        acc.vxx = L::fma(fxj, dx, acc.vxx);
        acc.vxy = L::fma(fxj, dy, acc.vxy);
        acc.vyx = L::fma(fyj, dx, acc.vyx);
        acc.vyy = L::fma(fyj, dy, acc.vyy);

        // Torques d/2 f_t on both; a bond's flexural moment M = k_r θ_r (+ partner),
        // −M on j and +M on i; the bond breaks when its neck stress exceeds σ_b.
        let tq = if F { L::mul(k.half, f_t) } else { k.zero };
        let (ti, tj) = if B && bonded == 0 {
            // No bond in the chunk (the rule once a packing's bonds have
            // broken): what the general branch computes with every bond mask
            // clear, without the moment and the breakage test.
            let theta_mem = ld(p.rot.add(q0));
            st(p.rot.add(q0), L::keep(in_range, theta_mem));
            let broken_out = (s_broken & in_range) & L::ge(h, k.zero);
            L::store_bytes_n(p.bond.add(q0), 0, 0, broken_out, bond_state::BROKEN, n);
            (L::add(tq, k.zero), L::sub(tq, k.zero))
        } else if B {
            let rel_omega = L::sub(om_j, om_i);
            let theta_mem = ld(p.rot.add(q0));
            let theta_old = L::select(newly, k.zero, theta_mem);
            let theta = L::add(theta_old, L::mul(rel_omega, k.dt));
            let k_r = L::mul(L::mul(L::mul(k.flex, a_e), a_e), a_e);
            let m_elastic = L::mul(k_r, theta);
            let mut moment = m_elastic;
            if V {
                moment = L::add(moment, L::mul(L::mul(k.visc, k_r), rel_omega));
            }
            let moment = L::keep(bonded, moment);
            // max(T/(π a²) + 4|M|/(π a³), 2|f_t|/(π a²)) > σ_b, times π a³.
            let area = L::mul(L::mul(k.pi, a_e), a_e);
            let normal = L::add(L::mul(tension, a_e), L::mul(k.four, L::abs(m_elastic)));
            let shear = L::mul(L::mul(k.two, L::abs(f_t)), a_e);
            let broke =
                bonded & L::gt(L::max(normal, shear), L::mul(L::mul(k.strength, area), a_e));
            let survive = bonded & !broke;
            acc.bonds += survive.count_ones();
            let theta_out = L::select(survive, theta, L::keep(in_range & !bonded, theta_mem));
            st(p.rot.add(q0), theta_out);
            let broken_out = (broke & touching) | ((s_broken & in_range) & L::ge(h, k.zero));
            L::store_bytes_n(
                p.bond.add(q0),
                survive,
                bond_state::BONDED,
                broken_out,
                bond_state::BROKEN,
                n,
            );
            (L::add(tq, moment), L::sub(tq, moment))
        } else {
            (tq, tq)
        };
        if F || B {
            L::store_records(
                out.rec.as_mut_ptr().add(oo).cast(),
                fxj,
                fyj,
                tj,
                L::neg(ti),
            );
        } else {
            L::store_pairs(out.force.as_mut_ptr().add(oo).cast(), fxj, fyj);
        }
    }
}
