//! Insertion order: a biased randomized insertion order (BRIO, Amenta, Choi and Rote
//! 2003) whose rounds are each sorted along a Hilbert curve, so that consecutive
//! points are close (short walks, warm caches) while the rounds keep the randomness
//! that bounds the expected work.

use rayon::prelude::*;

/// Bits per axis of the Hilbert grid (3 x 21 = 63-bit keys).
const BITS: u32 = 21;

/// Rounds smaller than this are not split further.
const MIN_ROUND: usize = 64;

/// Rounds at least this long are sorted on every thread.
const PAR_SORT: usize = 1 << 16;

/// Each round holds this fraction of the points that remain (CGAL's multiscale ratio).
const RATIO: f64 = 0.125;

/// The six permutations of three axes.
const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];

/// Skilling's Hilbert index as a state machine over the levels, top bit first: the
/// transform his algorithm has applied to the lower bits so far is a signed
/// permutation of the axes (48 of them), and his Gray decoding needs the parity of the
/// levels above (2): 96 states. `HILBERT[state][octant]` is the key's 3 bits at this
/// level and the next state (`digit | next << 3`); state 0 is the identity, parity 0.
/// The same keys as the textbook loops (`hilbert_key_loops` in the tests), in about
/// a fifth of the instructions.
static HILBERT: [[u16; 8]; 96] = hilbert_table();

const fn perm_index(p: [usize; 3]) -> usize {
    let mut k = 0;
    while k < 6 {
        if PERMS[k][0] == p[0] && PERMS[k][1] == p[1] && PERMS[k][2] == p[2] {
            return k;
        }
        k += 1;
    }
    0
}

const fn hilbert_table() -> [[u16; 8]; 96] {
    let mut t = [[0u16; 8]; 96];
    let mut state = 0;
    while state < 96 {
        let parity = (state & 1) as u32;
        let sigma = state >> 1;
        let pm = PERMS[sigma >> 3];
        let flip = sigma & 7;
        let mut oct = 0;
        while oct < 8 {
            // This level's bits after the transform: y[i] = x[pm[i]] ^ flip[i]
            // (axis a's bit is octant bit 2 - a).
            let mut y = [0u32; 3];
            let mut i = 0;
            while i < 3 {
                y[i] = ((oct >> (2 - pm[i])) & 1) as u32 ^ ((flip >> (2 - i)) & 1) as u32;
                i += 1;
            }
            // Skilling's step at this level, on the lower bits: for each axis i, invert
            // axis 0 if y[i] is set, else exchange axes 0 and i.
            let mut np = pm;
            let mut nf = [((flip >> 2) & 1) as u32, ((flip >> 1) & 1) as u32, (flip & 1) as u32];
            let mut i = 0;
            while i < 3 {
                if y[i] != 0 {
                    nf[0] ^= 1;
                } else if i != 0 {
                    let (a, b) = (np[0], np[i]);
                    np[0] = b;
                    np[i] = a;
                    let (a, b) = (nf[0], nf[i]);
                    nf[0] = b;
                    nf[i] = a;
                }
                i += 1;
            }
            // Gray decoding, then the inversion by the parity of the levels above.
            let x0 = y[0] ^ parity;
            let x1 = y[1] ^ y[0] ^ parity;
            let g2 = y[2] ^ y[1] ^ y[0];
            let x2 = g2 ^ parity;
            let digit = (x0 << 2) | (x1 << 1) | x2;
            let nsigma = perm_index(np) * 8 + ((nf[0] << 2) | (nf[1] << 1) | nf[2]) as usize;
            let next = nsigma * 2 + (parity ^ g2) as usize;
            t[state][oct] = (digit | ((next as u32) << 3)) as u16;
            oct += 1;
        }
        state += 1;
    }
    t
}

/// Hilbert index of a cell of the `BITS`-bit grid (Skilling's transpose-to-index, 3 axes).
#[inline]
fn hilbert_key(x: [u32; 3]) -> u64 {
    let mut state = 0usize;
    let mut key = 0u64;
    let mut b = BITS;
    while b > 0 {
        b -= 1;
        let oct = (((x[0] >> b) & 1) << 2) | (((x[1] >> b) & 1) << 1) | ((x[2] >> b) & 1);
        let e = HILBERT[state][oct as usize];
        key = (key << 3) | u64::from(e & 7);
        state = usize::from(e >> 3);
    }
    key
}

/// The 21 low bits of `v` moved to every third bit (bit i to bit 3i).
#[cfg(test)]
fn spread(v: u32) -> u64 {
    let mut x = u64::from(v) & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Hilbert keys of `points` on a grid over their bounding box.
pub fn hilbert_keys(points: &[[f64; 3]]) -> Vec<u64> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    // One scale for all axes keeps cells cubic.
    let span = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let cells = f64::from((1u32 << BITS) - 1);
    let scale = if span > 0.0 { cells / span } else { 0.0 };
    points
        .par_iter()
        .with_min_len(4096)
        .map(|p| {
            let q = |k: usize| ((p[k] - lo[k]) * scale).clamp(0.0, cells) as u32;
            hilbert_key([q(0), q(1), q(2)])
        })
        .collect()
}

/// The BRIO order of `points`: a seeded shuffle cut into rounds of growing size (the
/// last round holds 7/8 of the points, the one before 7/8 of the rest, ...), each
/// round sorted by Hilbert key (ties by index, so the order is deterministic).
/// Returns the order and the rounds' boundaries (`0 = b[0] < b[1] < ... = n`).
pub fn brio(points: &[[f64; 3]], seed: u64) -> (Vec<u32>, Vec<usize>) {
    let n = points.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut state = seed ^ 0x5DEE_CE66_D1CE_4E5B;
    for i in (1..n).rev() {
        let j = (splitmix(&mut state) % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    let keys = hilbert_keys(points);
    // Round boundaries, from the end.
    let mut ends = vec![n];
    let mut end = n;
    while end > MIN_ROUND {
        let start = (end as f64 * RATIO) as usize;
        ends.push(start);
        end = start;
    }
    ends.push(0);
    ends.reverse();
    ends.dedup();
    // Sort (key, index) pairs packed in one word each: no lookup per comparison, and
    // the pairs are unique, so any sort gives the one order.
    let parallel = rayon::current_num_threads() > 1;
    let mut packed: Vec<u128> = Vec::with_capacity(n);
    for w in ends.windows(2) {
        let round = &mut order[w[0]..w[1]];
        let pack = |i: u32| (u128::from(keys[i as usize]) << 32) | u128::from(i);
        packed.clear();
        if parallel && round.len() >= PAR_SORT {
            packed.par_extend(round.par_iter().with_min_len(4096).map(|&i| pack(i)));
            packed.par_sort_unstable();
            round.par_iter_mut().zip(packed.par_iter()).with_min_len(4096).for_each(|(o, &k)| *o = k as u32);
        } else {
            packed.extend(round.iter().map(|&i| pack(i)));
            packed.sort_unstable();
            for (o, &k) in round.iter_mut().zip(&packed) {
                *o = k as u32;
            }
        }
    }
    (order, ends)
}

/// splitmix64 step.
pub fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Skilling's transpose-to-Hilbert-index for 3 axes of `BITS` bits.
    fn hilbert_key_loops(mut x: [u32; 3]) -> u64 {
        let m = 1u32 << (BITS - 1);
        let mut q = m;
        while q > 1 {
            let p = q - 1;
            for i in 0..3 {
                if x[i] & q != 0 {
                    x[0] ^= p;
                } else {
                    let t = (x[0] ^ x[i]) & p;
                    x[0] ^= t;
                    x[i] ^= t;
                }
            }
            q >>= 1;
        }
        x[1] ^= x[0];
        x[2] ^= x[1];
        let mut t = 0;
        let mut q = m;
        while q > 1 {
            if x[2] & q != 0 {
                t ^= q - 1;
            }
            q >>= 1;
        }
        for v in &mut x {
            *v ^= t;
        }
        (spread(x[0]) << 2) | (spread(x[1]) << 1) | spread(x[2])
    }

    #[test]
    fn the_state_machine_gives_skillings_keys() {
        let mut state = 99u64;
        let top = (1u32 << BITS) - 1;
        for k in 0..200_000u32 {
            let r = splitmix(&mut state);
            let mut x =
                [(r & 0x1f_ffff) as u32, ((r >> 21) & 0x1f_ffff) as u32, ((r >> 42) & 0x1f_ffff) as u32];
            if k < 64 {
                x = [k & 3, (k >> 2) & 3, (k >> 4) & 3].map(|c| [0, 1, top - 1, top][c as usize]);
            }
            assert_eq!(hilbert_key(x), hilbert_key_loops(x), "{x:?}");
        }
    }

    #[test]
    fn spreading_interleaves_bits() {
        for v in [0u32, 1, 2, 0x1f_ffff, 0x15_5555, 12345] {
            let mut want = 0u64;
            for b in 0..21 {
                want |= u64::from((v >> b) & 1) << (3 * b);
            }
            assert_eq!(spread(v), want, "{v:#x}");
        }
    }

    #[test]
    fn hilbert_keys_walk_neighbouring_cells() {
        // On a 4 x 4 x 4 corner of the grid, consecutive keys are adjacent cells.
        let shift = BITS - 2;
        let mut cells: Vec<(u64, [u32; 3])> = Vec::new();
        for z in 0..4u32 {
            for y in 0..4u32 {
                for x in 0..4u32 {
                    cells.push((hilbert_key([x << shift, y << shift, z << shift]), [x, y, z]));
                }
            }
        }
        cells.sort_unstable();
        for w in cells.windows(2) {
            let d: u32 = (0..3).map(|k| w[0].1[k].abs_diff(w[1].1[k])).sum();
            assert_eq!(d, 1, "{:?} -> {:?}", w[0].1, w[1].1);
        }
    }

    #[test]
    fn brio_is_a_permutation_and_reproducible() {
        let pts: Vec<[f64; 3]> =
            (0..5000).map(|i| [(i % 17) as f64, (i % 13) as f64, (i % 7) as f64]).collect();
        let (o, rounds) = brio(&pts, 3);
        assert_eq!((rounds[0], rounds[rounds.len() - 1]), (0, 5000));
        let mut s = o.clone();
        s.sort_unstable();
        assert!(s.iter().enumerate().all(|(i, &v)| v as usize == i));
        assert_eq!(o, brio(&pts, 3).0);
        assert_ne!(o, brio(&pts, 4).0);
    }
}
