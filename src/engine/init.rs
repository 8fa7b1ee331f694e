//! The initial structure (MODEL.md §3.1): an isotropic, uniform, connected,
//! periodic cluster grown as a random tree, and the diagnostics that check it.
//!
//! Growth: draw a uniform random point of the cell, find the nearest placed
//! particle (minimum image), and attach a new particle to it at the bond
//! distance r_eq = d − h_eq in the direction of the point, if it overlaps no
//! other particle. Uniform random targets make the tree reach every part of
//! the cell at the same rate (the principle of rapidly-exploring random
//! trees), so the coverage is uniform and the contact directions isotropic;
//! the seed alone determines the result (ChaCha8, a value-stable generator).
//!
//! The alternative (issue 13's calibration axis): random sequential addition
//! of non-overlapping disks, the classical model of a random deposit without
//! aggregation; see [`random_sequential_addition`].

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

use super::neighbor::{nearest_image, wrap};
use super::params::InitialStructure;

/// Why an initial structure could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("initial structure: placed only {placed} of {particles} particles at density {density} after {attempts} attempts")]
pub struct GrowthError {
    pub placed: usize,
    pub particles: usize,
    pub density: f64,
    pub attempts: u64,
}

/// Uniform f64 in [0, 1) from the top 53 bits of a u64.
fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Spatial hash of placed particles for the growth.
struct Grid {
    cells: usize,
    size: f64,
    members: Vec<Vec<u32>>,
}

impl Grid {
    fn new(side: f64, min_size: f64) -> Self {
        let cells = ((side / min_size).floor() as usize).max(1);
        Grid {
            cells,
            size: side / cells as f64,
            members: vec![Vec::new(); cells * cells],
        }
    }

    fn cell(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = ((x / self.size) as usize).min(self.cells - 1);
        let cy = ((y / self.size) as usize).min(self.cells - 1);
        (cx, cy)
    }

    fn insert(&mut self, k: u32, x: f64, y: f64) {
        let (cx, cy) = self.cell(x, y);
        self.members[cy * self.cells + cx].push(k);
    }

    /// Whether no placed particle but `except` lies closer to (px, py) than
    /// `sqrt(min_dist2)` ≤ the cell size (minimum image). Cells are at least
    /// that wide, so rings 0 and 1 hold every closer particle (ring 0 is the
    /// whole cell when there is one grid cell).
    #[allow(clippy::too_many_arguments)]
    fn clear_of(
        &self,
        x: &[f64],
        y: &[f64],
        px: f64,
        py: f64,
        side: f64,
        min_dist2: f64,
        except: Option<u32>,
    ) -> bool {
        let (cx, cy) = self.cell(px, py);
        let ring_clear = |ring| {
            let mut free = true;
            self.ring(cx, cy, ring, |k| {
                free &= Some(k) == except || dist2(x, y, k, px, py, side) >= min_dist2
            });
            free
        };
        ring_clear(0) && (self.cells <= 1 || ring_clear(1))
    }

    /// Visit the particles of the cells at Chebyshev distance exactly `ring` from (cx, cy).
    fn ring(&self, cx: usize, cy: usize, ring: usize, mut visit: impl FnMut(u32)) {
        let c = self.cells as isize;
        let r = ring as isize;
        for oy in -r..=r {
            for ox in -r..=r {
                if ox.abs() != r && oy.abs() != r {
                    continue;
                }
                let nx = (cx as isize + ox).rem_euclid(c) as usize;
                let ny = (cy as isize + oy).rem_euclid(c) as usize;
                for &k in &self.members[ny * self.cells + nx] {
                    visit(k);
                }
            }
        }
    }
}

/// Where an attempt puts the next particle: its position, and the placed
/// particle it may touch (the tree's parent), or `None` to discard the attempt.
type Proposal = Option<(f64, f64, Option<u32>)>;

/// The loop both generators share: each attempt draws a uniform point of the
/// cell (x, then y), `propose` turns it into a position, and the particle is
/// placed there when no other placed particle lies closer than
/// `sqrt(min_dist2)`. The attempts are bounded (`attempts_per_particle` × N
/// + 100,000); running out is a [`GrowthError`].
fn place_sequentially(
    particles: usize,
    side: f64,
    seed: u64,
    min_dist2: f64,
    attempts_per_particle: u64,
    mut propose: impl FnMut(&Grid, &[f64], &[f64], f64, f64) -> Proposal,
) -> Result<(Vec<f64>, Vec<f64>), GrowthError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(particles);
    let mut y = Vec::with_capacity(particles);
    let mut grid = Grid::new(side, 1.0);
    let density = particles as f64 * std::f64::consts::FRAC_PI_4 / (side * side);
    let max_attempts = attempts_per_particle * particles as u64 + 100_000;
    let mut attempts = 0u64;
    while x.len() < particles {
        attempts += 1;
        if attempts > max_attempts {
            return Err(GrowthError {
                placed: x.len(),
                particles,
                density,
                attempts,
            });
        }
        let px = uniform(&mut rng) * side;
        let py = uniform(&mut rng) * side;
        let Some((nx, ny, parent)) = propose(&grid, &x, &y, px, py) else {
            continue;
        };
        if !grid.clear_of(&x, &y, nx, ny, side, min_dist2, parent) {
            continue;
        }
        let k = x.len() as u32;
        x.push(nx);
        y.push(ny);
        grid.insert(k, nx, ny);
    }
    Ok((x, y))
}

/// Grow the initial structure of `particles` unit disks in a periodic cell of
/// side `side`, neighbours at centre distance `bond_distance` (≤ 1). The first
/// particle is the first point drawn.
pub fn grow_tree(
    particles: usize,
    side: f64,
    bond_distance: f64,
    seed: u64,
) -> Result<(Vec<f64>, Vec<f64>), GrowthError> {
    let min_dist2 = (bond_distance * (1.0 - 1e-9)).powi(2);
    place_sequentially(
        particles,
        side,
        seed,
        min_dist2,
        2000,
        |grid, x, y, px, py| {
            if x.is_empty() {
                return Some((px, py, None));
            }
            let q = nearest(grid, x, y, px, py, side);
            let (dx, _) = nearest_image(px - x[q], side);
            let (dy, _) = nearest_image(py - y[q], side);
            let dist = (dx * dx + dy * dy).sqrt();
            if dist < 1e-12 {
                return None;
            }
            let nx = wrap(x[q] + bond_distance * dx / dist, side);
            let ny = wrap(y[q] + bond_distance * dy / dist, side);
            Some((nx, ny, Some(q as u32)))
        },
    )
}

/// Random sequential addition (RSA) of `particles` unit disks in a periodic
/// cell of side `side`: each attempt draws a uniform point and places a disk
/// there if no placed disk is closer than one diameter (minimum image);
/// otherwise the point is discarded. The result is a uniform, isotropic,
/// non-overlapping and contact-free arrangement; near RSA's jamming limit
/// (area fraction 0.547) the attempts per placed disk diverge, so the
/// attempts are bounded and an unreachable density is a [`GrowthError`].
pub fn random_sequential_addition(
    particles: usize,
    side: f64,
    seed: u64,
) -> Result<(Vec<f64>, Vec<f64>), GrowthError> {
    place_sequentially(particles, side, seed, 1.0, 20_000, |_, _, _, px, py| {
        Some((px, py, None))
    })
}

/// The initial structure a protocol asks for: positions of `particles` unit
/// disks in the periodic cell of side `side`; `bond_distance` is the tree's
/// centre distance (r_eq = d − h_eq).
pub fn build(
    kind: &InitialStructure,
    particles: usize,
    side: f64,
    bond_distance: f64,
    seed: u64,
) -> Result<(Vec<f64>, Vec<f64>), super::EngineError> {
    Ok(match kind {
        InitialStructure::Tree => grow_tree(particles, side, bond_distance, seed)?,
        InitialStructure::Rsa => random_sequential_addition(particles, side, seed)?,
        InitialStructure::File(f) => {
            return Err(super::EngineError::Structure(format!(
                "{}: a structure read from a file is not generated",
                f.path
            )))
        }
    })
}

/// Index of the placed particle nearest to (px, py), minimum image; ties to the lower index.
fn nearest(grid: &Grid, x: &[f64], y: &[f64], px: f64, py: f64, side: f64) -> usize {
    let (cx, cy) = grid.cell(px, py);
    let best = std::cell::Cell::new((f64::INFINITY, 0u32));
    let consider = |k: u32| {
        let d2 = dist2(x, y, k, px, py, side);
        let (b, bk) = best.get();
        if d2 < b || (d2 == b && k < bk) {
            best.set((d2, k));
        }
    };
    let mut ring = 0;
    loop {
        if 2 * ring + 1 > grid.cells {
            (0..x.len() as u32).for_each(consider);
            break;
        }
        grid.ring(cx, cy, ring, consider);
        // Cells of ring r+1 and beyond are at least r cell sizes away.
        let (b, _) = best.get();
        let found = b.is_finite() && b.sqrt() <= ring as f64 * grid.size;
        if found {
            break;
        }
        ring += 1;
    }
    best.get().1 as usize
}

fn dist2(x: &[f64], y: &[f64], k: u32, px: f64, py: f64, side: f64) -> f64 {
    let (dx, _) = nearest_image(px - x[k as usize], side);
    let (dy, _) = nearest_image(py - y[k as usize], side);
    dx * dx + dy * dy
}

/// Pairs closer than `range` (minimum image), by brute force: for diagnostics.
pub fn neighbours_within(
    x: &[f64],
    y: &[f64],
    side: f64,
    range: f64,
) -> Vec<(usize, usize, f64, f64)> {
    let mut out = Vec::new();
    for a in 0..x.len() {
        for b in a + 1..x.len() {
            let (dx, _) = nearest_image(x[b] - x[a], side);
            let (dy, _) = nearest_image(y[b] - y[a], side);
            if dx * dx + dy * dy < range * range {
                out.push((a, b, dx, dy));
            }
        }
    }
    out
}

/// Structure diagnostics of MODEL.md §3.1.
#[derive(Clone, Debug, PartialEq)]
pub struct StructureReport {
    /// Connected components of the contact graph (1 for a single cluster).
    pub components: usize,
    /// Extent of the cluster unwrapped from particle 0 along the contacts, in
    /// units of the cell side (≥ 1 in both directions: it spans the cell and
    /// joins itself across the periodic boundaries).
    pub span: [f64; 2],
    /// Contacts that cross the periodic boundary in x and in y.
    pub boundary_contacts: [usize; 2],
    /// Fabric tensor of contact normals ⟨n⊗n⟩: [xx, xy, yy].
    pub fabric: [f64; 3],
    /// Variance of particle counts in `boxes`×`boxes` boxes divided by the
    /// binomial variance of independent uniform points (1 for ideal random
    /// coverage, ≪ 1 for a regular one, ≫ 1 for clustering).
    pub count_variance_ratio: f64,
    pub boxes: usize,
}

/// Diagnose a structure; `contact_range` is the centre distance counted as a contact.
pub fn diagnose(
    x: &[f64],
    y: &[f64],
    side: f64,
    contact_range: f64,
    boxes: usize,
) -> StructureReport {
    let n = x.len();
    let contacts = neighbours_within(x, y, side, contact_range);
    let mut adjacency = vec![Vec::new(); n];
    let mut fabric = [0.0; 3];
    let mut boundary_contacts = [0usize; 2];
    for &(a, b, dx, dy) in &contacts {
        adjacency[a].push((b, dx, dy));
        adjacency[b].push((a, -dx, -dy));
        let r = (dx * dx + dy * dy).sqrt();
        let (nx, ny) = (dx / r, dy / r);
        fabric[0] += nx * nx;
        fabric[1] += nx * ny;
        fabric[2] += ny * ny;
        if (x[b] - x[a]).abs() > 0.5 * side {
            boundary_contacts[0] += 1;
        }
        if (y[b] - y[a]).abs() > 0.5 * side {
            boundary_contacts[1] += 1;
        }
    }
    let m = contacts.len().max(1) as f64;
    for f in &mut fabric {
        *f /= m;
    }
    // Components, and the unwrapped extent of the component of particle 0.
    let mut component = vec![usize::MAX; n];
    let mut ux = vec![0.0; n];
    let mut uy = vec![0.0; n];
    let mut components = 0;
    let mut span = [0.0; 2];
    for start in 0..n {
        if component[start] != usize::MAX {
            continue;
        }
        let (mut lo, mut hi) = ([x[start], y[start]], [x[start], y[start]]);
        component[start] = components;
        ux[start] = x[start];
        uy[start] = y[start];
        let mut stack = vec![start];
        while let Some(a) = stack.pop() {
            for &(b, dx, dy) in &adjacency[a] {
                if component[b] == usize::MAX {
                    component[b] = components;
                    ux[b] = ux[a] + dx;
                    uy[b] = uy[a] + dy;
                    lo = [lo[0].min(ux[b]), lo[1].min(uy[b])];
                    hi = [hi[0].max(ux[b]), hi[1].max(uy[b])];
                    stack.push(b);
                }
            }
        }
        if components == 0 {
            span = [(hi[0] - lo[0]) / side, (hi[1] - lo[1]) / side];
        }
        components += 1;
    }
    // Coarse-grained density: counts of centres per box.
    let mut counts = vec![0usize; boxes * boxes];
    for k in 0..n {
        let bx = ((x[k] / side * boxes as f64) as usize).min(boxes - 1);
        let by = ((y[k] / side * boxes as f64) as usize).min(boxes - 1);
        counts[by * boxes + bx] += 1;
    }
    let mean = n as f64 / (boxes * boxes) as f64;
    let var = counts
        .iter()
        .map(|&c| (c as f64 - mean).powi(2))
        .sum::<f64>()
        / (boxes * boxes) as f64;
    let p = 1.0 / (boxes * boxes) as f64;
    let binomial = n as f64 * p * (1.0 - p);
    StructureReport {
        components,
        span,
        boundary_contacts,
        fabric,
        count_variance_ratio: var / binomial,
        boxes,
    }
}
