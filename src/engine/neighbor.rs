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
    /// Where each cell's particles start in the sorted arrays (one more
    /// entry than cells: the end).
    cell_start: Vec<u32>,
    cell_of: Vec<u32>,
    /// The particles sorted by cell, ascending index within a cell, with
    /// their coordinates, so that a cell's candidates are read in a row.
    sorted: Vec<u32>,
    sorted_x: Vec<f64>,
    sorted_y: Vec<f64>,
    /// The counting sort's cursor per cell.
    cell_fill: Vec<u32>,
    /// One particle's near and far partners (j, images), in scan order: as
    /// long as the particles, the most a scan of nine distinct cells finds.
    scratch_near: Vec<(u32, f64, f64)>,
    scratch_far: Vec<(u32, f64, f64)>,
    fresh: PairList,
}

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
    /// A counting sort of the particles by cell (`cells` × `cells` of side
    /// `cell_size`): each cell's particles in ascending index order, the
    /// order in which the scan of [`NeighborSearch::rebuild`] visits them.
    fn sort_by_cell(&mut self, x: &[f64], y: &[f64], cells: usize, cell_size: f64) {
        let n = x.len();
        self.cell_start.clear();
        self.cell_start.resize(cells * cells + 1, 0);
        self.cell_of.clear();
        for k in 0..n {
            let cx = ((x[k] / cell_size) as usize).min(cells - 1);
            let cy = ((y[k] / cell_size) as usize).min(cells - 1);
            let c = cy * cells + cx;
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..cells * cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.resize(n, 0);
        self.sorted_x.resize(n, 0.0);
        self.sorted_y.resize(n, 0.0);
        self.cell_fill.clone_from(&self.cell_start);
        for k in 0..n {
            let c = self.cell_of[k] as usize;
            let t = self.cell_fill[c] as usize;
            self.cell_fill[c] += 1;
            self.sorted[t] = k as u32;
            self.sorted_x[t] = x[k];
            self.sorted_y[t] = y[k];
        }
    }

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
            self.sort_by_cell(x, y, cells, cell_size);
            self.scratch_near.resize(n, (0, 0.0, 0.0));
            self.scratch_far.resize(n, (0, 0.0, 0.0));
            let around = |c: usize| {
                [
                    if c == 0 { cells - 1 } else { c - 1 },
                    c,
                    if c + 1 == cells { 0 } else { c + 1 },
                ]
            };
            for a in 0..n {
                let start = self.fresh.len();
                let c = self.cell_of[a] as usize;
                let (xa, ya) = (x[a], y[a]);
                let (mut near_count, mut far_count) = (0, 0);
                for row in around(c / cells) {
                    for col in around(c % cells) {
                        let nc = row * cells + col;
                        let (s, e) = (
                            self.cell_start[nc] as usize,
                            self.cell_start[nc + 1] as usize,
                        );
                        // Branch-free: every candidate is written to both
                        // scratch lists, and each list's length advances
                        // only if it belongs there (the scan's order kept).
                        for t in s..e {
                            let b = self.sorted[t];
                            let (dx, kx) = nearest_image(self.sorted_x[t] - xa, side);
                            let (dy, ky) = nearest_image(self.sorted_y[t] - ya, side);
                            let r2 = dx * dx + dy * dy;
                            let later = b as usize > a;
                            let within_near = r2 < near2;
                            let near = later & within_near;
                            let far = later & !within_near & (r2 < range2);
                            self.scratch_near[near_count] = (b, kx, ky);
                            near_count += usize::from(near);
                            self.scratch_far[far_count] = (b, kx, ky);
                            far_count += usize::from(far);
                        }
                    }
                }
                for &(b, kx, ky) in &self.scratch_near[..near_count] {
                    self.fresh.push(a as u32, b, kx, ky);
                }
                for &(b, kx, ky) in &self.scratch_far[..far_count] {
                    self.fresh.push_far(a as u32, b, kx, ky);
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
