//! Small deterministic scenes at fixed cell: jittered square lattices.

use sweep::engine::Structure;

/// SplitMix64: a deterministic hash of (seed, index) to a uniform number in [−1, 1).
pub fn hash_unit(seed: u64, k: u64) -> f64 {
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(k.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(0x94D0_49BB_1331_11EB);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// A `side_n` × `side_n` square lattice of spacing 1 (density π/4) in a cell
/// of side `side_n` d, jitter ±`jitter` per coordinate, velocities and spins
/// ±`speed`, total momentum removed.
pub fn jittered(side_n: usize, seed: u64, jitter: f64, speed: f64) -> Structure {
    let n = side_n * side_n;
    let side = side_n as f64;
    let mut s = Structure::at_rest(vec![0.0; n], vec![0.0; n], side);
    for a in 0..side_n {
        for b in 0..side_n {
            let k = a * side_n + b;
            let q = 8 * k as u64;
            s.x[k] = a as f64 + 0.5 + jitter * hash_unit(seed, q);
            s.y[k] = b as f64 + 0.5 + jitter * hash_unit(seed, q + 1);
            s.vx[k] = speed * hash_unit(seed, q + 2);
            s.vy[k] = speed * hash_unit(seed, q + 3);
            s.omega[k] = speed * hash_unit(seed, q + 4);
        }
    }
    let mx = s.vx.iter().sum::<f64>() / n as f64;
    let my = s.vy.iter().sum::<f64>() / n as f64;
    s.vx.iter_mut().for_each(|v| *v -= mx);
    s.vy.iter_mut().for_each(|v| *v -= my);
    s
}
