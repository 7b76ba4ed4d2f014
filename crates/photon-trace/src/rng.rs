//! A counter-based random number generator: the numbers of photon `k` depend only on
//! `(seed, k)`, never on which thread traced it or which photons came before, so a run is
//! reproducible whatever the thread count and a shard traces exactly its part of the one
//! photon sequence of the whole run.

/// SplitMix64's finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Weyl increment of SplitMix64 (odd, the golden ratio in 64 bits).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// The random stream of one photon: draw `i` is `mix64(key + i * GAMMA)` with `key` a hash of
/// the run's seed and the photon's global index.
#[derive(Clone, Debug)]
pub struct PhotonRng {
    key: u64,
    counter: u64,
}

impl PhotonRng {
    /// The stream of photon `index` (global over the whole run, shards included) for `seed`.
    pub fn new(seed: u64, index: u64) -> PhotonRng {
        // Two rounds of mixing so that neighbouring (seed, index) pairs get unrelated keys.
        let key = mix64(mix64(seed ^ 0x5851_f42d_4c95_7f2d).wrapping_add(mix64(index)));
        PhotonRng { key, counter: 0 }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.counter = self.counter.wrapping_add(1);
        mix64(self.key.wrapping_add(self.counter.wrapping_mul(GAMMA)))
    }

    /// A uniform number in [0, 1) with 24 bits (every value exact in f32).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// A uniform number in [0, 1) with 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_and_index_give_the_same_stream() {
        let mut a = PhotonRng::new(7, 123_456);
        let mut b = PhotonRng::new(7, 123_456);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn neighbouring_indices_and_seeds_differ() {
        let first = |seed, index| PhotonRng::new(seed, index).next_u64();
        assert_ne!(first(1, 0), first(1, 1));
        assert_ne!(first(1, 0), first(2, 0));
        assert_ne!(first(0, 1), first(1, 0));
    }

    #[test]
    fn uniform_moments_and_range() {
        // Mean 1/2 and variance 1/12 over photons' first draws (the streams used in practice).
        let n = 200_000;
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        for k in 0..n {
            let mut r = PhotonRng::new(42, k);
            let u = r.next_f32();
            assert!((0.0..1.0).contains(&u));
            let v = r.next_f64();
            assert!((0.0..1.0).contains(&v));
            s += u as f64;
            s2 += (u as f64) * (u as f64);
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        // Standard error of the mean is sqrt(1/12/n) ~ 6.5e-4: allow 5 of them.
        assert!(
            (mean - 0.5).abs() < 5.0 * (1.0f64 / 12.0 / n as f64).sqrt(),
            "mean {mean}"
        );
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "variance {var}");
    }

    #[test]
    fn successive_draws_are_uncorrelated() {
        let n = 100_000;
        let mut c = 0.0f64;
        for k in 0..n {
            let mut r = PhotonRng::new(3, k);
            let a = r.next_f64() - 0.5;
            let b = r.next_f64() - 0.5;
            c += a * b;
        }
        // Var(a b) = 1/144: the sample covariance has standard error 1/(12 sqrt(n)).
        let cov = c / n as f64;
        assert!(
            cov.abs() < 5.0 / (12.0 * (n as f64).sqrt()),
            "covariance {cov}"
        );
    }
}
