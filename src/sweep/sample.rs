//! Which point is where: a point's varied values are a pure function of its index (random
//! samples hash the seed and the index; Latin strata come from a keyed bijection on the
//! indices), so shards and `--resume` are slices of one sequence and memory stays flat.

use crate::check::sweep::{Sampling, SweepPlan, VarySpec};

/// splitmix64: a good 64-bit mix, used for per-point random numbers.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

pub fn unit_f64(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// A keyed bijection of `0..n` (a 4-round Feistel network with cycle walking), so Latin
/// hypercube strata need no stored permutation: memory stays flat for any n.
pub fn permute(i: u64, n: u64, key: u64) -> u64 {
    if n <= 1 {
        return 0;
    }
    let bits = 64 - (n - 1).leading_zeros();
    let half = bits.div_ceil(2);
    let mask = (1u64 << half) - 1;
    let mut x = i;
    loop {
        let (mut l, mut r) = (x >> half, x & mask);
        for round in 0..4u64 {
            let f = mix(r ^ key.rotate_left(round as u32 * 16) ^ round) & mask;
            let nl = r;
            r = (l ^ f) & mask;
            l = nl;
        }
        x = (l << half) | r;
        if x < n {
            return x;
        }
    }
}

impl SweepPlan {
    /// The varied values (SI) of point `i`.
    pub fn point(&self, i: u64) -> Vec<f64> {
        let d = self.vary.len();
        let mut out = vec![0.0; d];
        match self.sampling {
            Sampling::Grid => {
                let mut rest = i;
                for k in (0..d).rev() {
                    let n = self.vary[k].levels.len();
                    out[k] = self.vary[k].levels.at(rest % n);
                    rest /= n;
                }
            }
            Sampling::Random { seed, .. } => {
                for (k, v) in self.vary.iter().enumerate() {
                    let u = unit_f64(mix(mix(seed ^ (k as u64) << 56) ^ i));
                    out[k] = level_at(v, u);
                }
            }
            Sampling::Latin { n, seed } => {
                for (k, v) in self.vary.iter().enumerate() {
                    let key = mix(seed.wrapping_add(k as u64));
                    let stratum = permute(i, n, key);
                    let u = unit_f64(mix(key ^ i.wrapping_mul(0x9E37_79B9)));
                    out[k] = level_at(v, (stratum as f64 + u) / n as f64);
                }
            }
        }
        out
    }
}

/// The value at fraction `u` in [0, 1) of a parameter's range (continuous) or list.
fn level_at(v: &VarySpec, u: f64) -> f64 {
    let n = v.levels.len();
    if v.levels.continuous() {
        let (lo, hi) = (v.levels.first(), v.levels.last());
        lo + u * (hi - lo)
    } else {
        v.levels.at(((u * n as f64) as u64).min(n - 1))
    }
}
