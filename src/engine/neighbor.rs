//! O(N) neighbour search: cell lists build a Verlet pair list with a skin; contact
//! history travels with the pairs across rebuilds.
//!
//! The list holds each pair (i < j) once, sorted by (i, j), with the periodic
//! image of j that is nearest to i at build time. Positions are wrapped into
//! the cell only at a rebuild, so between rebuilds the stored image stays valid
//! and the kernel needs no minimum-image test: x_j − x_i + k L.

use serde::{Deserialize, Serialize};

/// Pairs of the list that cannot touch or bond before the next rebuild: at
/// the build they were farther apart than the contact range plus the skin, so
/// the same criterion that keeps the list valid keeps them out of contact.
/// They feel the attraction only and carry no history.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FarPairs {
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    pub image_x: Vec<f64>,
    pub image_y: Vec<f64>,
}

impl FarPairs {
    pub fn len(&self) -> usize {
        self.i.len()
    }

    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }
}

/// Verlet pair list with per-pair contact history (structure of arrays): the
/// pairs that may touch (all laws) and, apart, the [`FarPairs`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PairList {
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    /// Image of j in multiples of the cell side (−1, 0, 1), as f64 for the kernel.
    pub image_x: Vec<f64>,
    pub image_y: Vec<f64>,
    /// Tangential displacement ξ accumulated since the contact formed (units of d).
    pub tangential: Vec<f64>,
    /// Bond state, see [`crate::engine::contact::bond::state`].
    pub bond: Vec<u8>,
    /// Relative rotation θ_r since the bond formed (rad).
    pub rotation: Vec<f64>,
    /// The pairs in the list range that cannot touch before the next rebuild.
    pub far: FarPairs,
}

impl PairList {
    /// Pairs that may touch (the far pairs are counted by `far.len()`).
    pub fn len(&self) -> usize {
        self.i.len()
    }

    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    fn clear(&mut self) {
        self.far.i.clear();
        self.far.j.clear();
        self.far.image_x.clear();
        self.far.image_y.clear();
        self.i.clear();
        self.j.clear();
        self.image_x.clear();
        self.image_y.clear();
        self.tangential.clear();
        self.bond.clear();
        self.rotation.clear();
    }

    fn push(&mut self, i: u32, j: u32, kx: f64, ky: f64) {
        self.i.push(i);
        self.j.push(j);
        self.image_x.push(kx);
        self.image_y.push(ky);
        self.tangential.push(0.0);
        self.bond.push(0);
        self.rotation.push(0.0);
    }

    fn push_far(&mut self, i: u32, j: u32, kx: f64, ky: f64) {
        self.far.i.push(i);
        self.far.j.push(j);
        self.far.image_x.push(kx);
        self.far.image_y.push(ky);
    }

    /// Whether a pair carries history that must not be lost.
    fn has_history(&self, p: usize) -> bool {
        self.tangential[p] != 0.0 || self.bond[p] != 0 || self.rotation[p] != 0.0
    }
}

/// Scratch of the neighbour search, reused across rebuilds (never serialised).
#[derive(Clone, Debug, Default)]
pub struct NeighborSearch {
    cell_head: Vec<u32>,
    cell_next: Vec<u32>,
    cell_of: Vec<u32>,
    fresh: PairList,
}

const NONE: u32 = u32::MAX;

/// Wrap a coordinate into [0, side).
#[inline]
pub fn wrap(x: f64, side: f64) -> f64 {
    let mut w = x - side * (x / side).floor();
    if w >= side {
        w -= side;
    }
    if w < 0.0 {
        w = 0.0;
    }
    w
}

/// Minimum-image offset of `dx` in a periodic cell of side `side`, returned with
/// the image count k such that dx + k·side is the nearest image (|dx| < side).
#[inline]
pub fn nearest_image(dx: f64, side: f64) -> (f64, f64) {
    if dx > 0.5 * side {
        (dx - side, -1.0)
    } else if dx < -0.5 * side {
        (dx + side, 1.0)
    } else {
        (dx, 0.0)
    }
}

impl NeighborSearch {
    /// Rebuild `pairs` for all pairs closer than `range`, carrying history
    /// over; those at `near_range` or beyond go to the far pairs.
    ///
    /// Wraps `x`, `y` into [0, side) first. Requires side > 2 range (checked by
    /// the caller at set-up), so that each pair has a single image in range.
    pub fn rebuild(
        &mut self,
        x: &mut [f64],
        y: &mut [f64],
        side: f64,
        range: f64,
        near_range: f64,
        pairs: &mut PairList,
    ) {
        let near2 = near_range * near_range;
        let n = x.len();
        for k in 0..n {
            x[k] = wrap(x[k], side);
            y[k] = wrap(y[k], side);
        }
        let range2 = range * range;
        self.fresh.clear();
        let cells = (side / range).floor() as usize;
        if cells >= 3 {
            let cell_size = side / cells as f64;
            self.cell_head.clear();
            self.cell_head.resize(cells * cells, NONE);
            self.cell_next.clear();
            self.cell_next.resize(n, NONE);
            self.cell_of.clear();
            self.cell_of.resize(n, 0);
            // Insert in reverse so that each cell's chain runs in ascending index order.
            for k in (0..n).rev() {
                let cx = ((x[k] / cell_size) as usize).min(cells - 1);
                let cy = ((y[k] / cell_size) as usize).min(cells - 1);
                let c = cy * cells + cx;
                self.cell_of[k] = c as u32;
                self.cell_next[k] = self.cell_head[c];
                self.cell_head[c] = k as u32;
            }
            for a in 0..n {
                let start = self.fresh.len();
                let c = self.cell_of[a] as usize;
                let (cx, cy) = (c % cells, c / cells);
                for oy in [cells - 1, 0, 1] {
                    for ox in [cells - 1, 0, 1] {
                        let nc = ((cy + oy) % cells) * cells + (cx + ox) % cells;
                        let mut b = self.cell_head[nc];
                        while b != NONE {
                            let bu = b as usize;
                            if bu > a {
                                let (dx, kx) = nearest_image(x[bu] - x[a], side);
                                let (dy, ky) = nearest_image(y[bu] - y[a], side);
                                let r2 = dx * dx + dy * dy;
                                if r2 < near2 {
                                    self.fresh.push(a as u32, b, kx, ky);
                                } else if r2 < range2 {
                                    self.fresh.push_far(a as u32, b, kx, ky);
                                }
                            }
                            b = self.cell_next[bu];
                        }
                    }
                }
                sort_segment(&mut self.fresh, start);
            }
        } else {
            for a in 0..n {
                for b in a + 1..n {
                    let (dx, kx) = nearest_image(x[b] - x[a], side);
                    let (dy, ky) = nearest_image(y[b] - y[a], side);
                    let r2 = dx * dx + dy * dy;
                    if r2 < near2 {
                        self.fresh.push(a as u32, b as u32, kx, ky);
                    } else if r2 < range2 {
                        self.fresh.push_far(a as u32, b as u32, kx, ky);
                    }
                }
            }
        }
        carry_history(pairs, &mut self.fresh);
        std::mem::swap(pairs, &mut self.fresh);
    }
}

/// Sort the pairs of one particle (from `start` to the end) by j, keeping the
/// parallel arrays together. Segments are short (≈ 10 pairs): insertion sort.
fn sort_segment(list: &mut PairList, start: usize) {
    let end = list.len();
    for k in start + 1..end {
        let mut m = k;
        while m > start && list.j[m - 1] > list.j[m] {
            list.j.swap(m - 1, m);
            list.image_x.swap(m - 1, m);
            list.image_y.swap(m - 1, m);
            m -= 1;
        }
    }
}

/// Copy the history of pairs present in both lists from `old` to `new`
/// (both sorted by (i, j)); a pair with history that vanished from the list is
/// a bug in the rebuild criterion.
fn carry_history(old: &PairList, new: &mut PairList) {
    let (mut a, mut b) = (0, 0);
    while a < old.len() && b < new.len() {
        let ka = (old.i[a], old.j[a]);
        let kb = (new.i[b], new.j[b]);
        match ka.cmp(&kb) {
            std::cmp::Ordering::Equal => {
                new.tangential[b] = old.tangential[a];
                new.bond[b] = old.bond[a];
                new.rotation[b] = old.rotation[a];
                a += 1;
                b += 1;
            }
            std::cmp::Ordering::Less => {
                debug_assert!(
                    !old.has_history(a),
                    "pair {ka:?} with history left the list"
                );
                a += 1;
            }
            std::cmp::Ordering::Greater => b += 1,
        }
    }
    debug_assert!((a..old.len()).all(|p| !old.has_history(p)));
}
