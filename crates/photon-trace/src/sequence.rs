//! Where a photon's emission numbers come from. With independent random numbers (plain Monte
//! Carlo) the photons of a run clump and leave gaps by chance; a low-discrepancy sequence
//! spreads them evenly over the emission region, which lowers the error of the caustic at the
//! same photon count.
//!
//! [`Sequence::R2`] is Roberts' R2 sequence (2018), the two-dimensional Kronecker sequence
//! `x_k = s + k (1/g, 1/g^2) mod 1` with `g` the plastic number (`g^3 = g + 1`), indexed by the
//! photon's global number `k` and rotated by a random shift `s` (Cranley and Patterson 1976)
//! hashed from the run's seed and the light. It keeps what the random emission guarantees:
//!
//! - unbiased: with a uniform random shift, every photon's point is uniform on the square, so
//!   the expected map is that of the random emission (the shift is a hash, as the random
//!   numbers are);
//! - deterministic: photon `k`'s point depends only on `(seed, light, k)`, so the output is the
//!   same with any thread count, and shards are interleaved parts of one run;
//! - every shard a valid map: the photons `k = i, i + n, i + 2n, ...` are the Kronecker
//!   sequence of step `n (1/g, 1/g^2)`, evenly spread as well (unlike a Sobol' sequence, whose
//!   photons of one residue modulo a power of two all fall in one slice of the first dimension);
//! - independent seeds: independent shifts, so maps of different seeds can be averaged.
//!
//! Only the emission's two numbers come from the sequence; the later ones (Fresnel, Russian
//! roulette, the RGBE dither) come from the photon's counter-based [`crate::rng::PhotonRng`].
//!
//! The sequence is computed in 64-bit fixed point with wrapping arithmetic: exact for any `k`
//! (a float `k / g` would lose the fraction's bits as `k` grows), with period 2^64.

use std::fmt;
use std::str::FromStr;

use crate::rng::mix64;

/// The source of photon `k`'s emission numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sequence {
    /// Independent random numbers from the photon's counter-based generator.
    Random,
    /// Roberts' R2 low-discrepancy sequence with a random shift per seed and light.
    #[default]
    R2,
}

impl Sequence {
    pub const NAMES: [&'static str; 2] = ["random", "r2"];
}

impl FromStr for Sequence {
    type Err = String;
    fn from_str(s: &str) -> Result<Sequence, String> {
        match s {
            "random" => Ok(Sequence::Random),
            "r2" => Ok(Sequence::R2),
            _ => Err(format!(
                "unknown sequence `{s}` (expected one of: {})",
                Sequence::NAMES.join(", ")
            )),
        }
    }
}

impl fmt::Display for Sequence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Sequence::Random => "random",
            Sequence::R2 => "r2",
        })
    }
}

/// `2^64 / g` and `2^64 / g^2`, rounded (both odd, so the sequence's period is 2^64).
const R2_STEP: [u64; 2] = [0xc13f_a9a9_02a6_328f, 0x91e1_0da5_c79e_7b1d];

/// The R2 sequence of one `(seed, light)`: its random shift, hashed once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct R2 {
    shift: [u64; 2],
}

impl R2 {
    pub fn new(seed: u64, light: u64) -> R2 {
        let key = mix64(mix64(seed ^ 0x2545_f491_4f6c_dd1d).wrapping_add(mix64(light)));
        R2 {
            shift: [1, 2].map(|d| mix64(key.wrapping_add(d))),
        }
    }

    /// The two uniform numbers of photon `k`.
    #[inline]
    pub fn at(&self, k: u64) -> [f64; 2] {
        self.bits(k)
            .map(|bits| (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64))
    }

    /// Photon `k`'s point in 64-bit fixed point: [`R2::at`] is its top 53 bits.
    #[inline]
    pub fn bits(&self, k: u64) -> [u64; 2] {
        [0, 1].map(|d| self.shift[d].wrapping_add(k.wrapping_mul(R2_STEP[d])))
    }
}

/// The two uniform numbers of photon `k` from the R2 sequence of `(seed, light)`.
pub fn r2(seed: u64, light: u64, k: u64) -> [f64; 2] {
    R2::new(seed, light).at(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::PhotonRng;

    #[test]
    fn parses_and_prints() {
        for s in Sequence::NAMES {
            assert_eq!(s.parse::<Sequence>().unwrap().to_string(), s);
        }
        assert!("sobol".parse::<Sequence>().is_err());
    }

    /// The step is 1/g and 1/g^2 to 2^-64.
    #[test]
    fn the_step_is_the_plastic_numbers_inverse_powers() {
        let g = 1.324_717_957_244_746_f64;
        assert!((g * g * g - g - 1.0).abs() < 1e-14);
        let two64 = 2f64.powi(64);
        assert!((R2_STEP[0] as f64 / two64 - 1.0 / g).abs() < 1e-15);
        assert!((R2_STEP[1] as f64 / two64 - 1.0 / (g * g)).abs() < 1e-15);
    }

    /// Consecutive points step by (1/g, 1/g^2) modulo 1, also far into the sequence.
    #[test]
    fn points_step_by_the_generator_at_any_index() {
        let g = 1.324_717_957_244_746_f64;
        for k in [0u64, 1, 1000, 1 << 40, u64::MAX - 1] {
            let (a, b) = (r2(3, 0, k), r2(3, 0, k.wrapping_add(1)));
            for (d, step) in [1.0 / g, 1.0 / (g * g)].into_iter().enumerate() {
                let diff = (b[d] - a[d] - step).rem_euclid(1.0);
                let diff = diff.min(1.0 - diff);
                assert!(diff < 1e-12, "k = {k}, dimension {d}: off by {diff}");
            }
        }
    }

    /// Count of points of `pts` in each of `m` x `m` cells of the square.
    fn counts(pts: &[[f64; 2]], m: usize) -> Vec<usize> {
        let mut c = vec![0; m * m];
        for p in pts {
            let (i, j) = ((p[0] * m as f64) as usize, (p[1] * m as f64) as usize);
            c[i.min(m - 1) * m + j.min(m - 1)] += 1;
        }
        c
    }

    /// Far more even than random points: 10,000 points in 10 x 10 cells hold 100 +- 6 each
    /// (measured: 4), every shard of 4 (as many points, every fourth) 100 +- 10 (measured:
    /// 5 to 7), where random points are off by 10 typically and about 30 in the worst cell.
    #[test]
    fn points_and_every_shard_are_evenly_spread() {
        let n = 10_000u64;
        let worst = |pts: &[[f64; 2]], expected: f64| {
            counts(pts, 10)
                .iter()
                .map(|&c| (c as f64 - expected).abs())
                .fold(0.0, f64::max)
        };
        let run: Vec<[f64; 2]> = (0..n).map(|k| r2(9, 0, k)).collect();
        assert!(worst(&run, 100.0) <= 6.0, "{}", worst(&run, 100.0));
        for i in 0..4 {
            let shard: Vec<[f64; 2]> = (0..n).map(|j| r2(9, 0, i + 4 * j)).collect();
            assert!(
                worst(&shard, 100.0) <= 10.0,
                "shard {i}: {}",
                worst(&shard, 100.0)
            );
        }
        // Random points for comparison (the check means something).
        let random: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let mut r = PhotonRng::new(9, k);
                [r.next_f64(), r.next_f64()]
            })
            .collect();
        assert!(worst(&random, 100.0) > 15.0, "{}", worst(&random, 100.0));
    }

    /// The shift is uniform: over many seeds, photon 0's point has the uniform's mean and
    /// variance in each dimension, and the two dimensions and different lights are uncorrelated.
    #[test]
    fn shifts_are_uniform_and_independent() {
        let n = 100_000u64;
        let (mut s, mut s2, mut cross, mut lights) = ([0.0; 2], [0.0; 2], 0.0, 0.0);
        for seed in 0..n {
            let p = r2(seed, 0, 12345);
            let q = r2(seed, 1, 12345);
            for d in 0..2 {
                s[d] += p[d];
                s2[d] += p[d] * p[d];
            }
            cross += (p[0] - 0.5) * (p[1] - 0.5);
            lights += (p[0] - 0.5) * (q[0] - 0.5);
        }
        let nf = n as f64;
        for d in 0..2 {
            let mean = s[d] / nf;
            assert!(
                (mean - 0.5).abs() < 5.0 * (1.0 / 12.0 / nf).sqrt(),
                "mean {mean}"
            );
            assert!((s2[d] / nf - mean * mean - 1.0 / 12.0).abs() < 2e-3);
        }
        for c in [cross, lights] {
            assert!(
                (c / nf).abs() < 5.0 / (12.0 * nf.sqrt()),
                "covariance {}",
                c / nf
            );
        }
    }
}
