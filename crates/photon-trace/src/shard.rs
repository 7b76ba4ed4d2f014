//! Shards and the split of the photon sequence. The run's photons are numbered 0..P; the lights
//! take contiguous ranges in proportion to their power, and shard `i` of `n` traces the photons
//! numbered i, i + n, i + 2n, ... Every photon's random numbers and power depend only on its
//! global number (and on P and the light's count, which all shards share), so the shards
//! together hold exactly the photons of the single run. Interleaving (rather than contiguous
//! blocks) makes every shard a fair sample of all the lights: any subset of the shards, merged,
//! is itself a correctly normalised (smaller) map.

use std::fmt;
use std::ops::Range;
use std::str::FromStr;

/// `--shard I/N`: the I-th (0-based) of N parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// The whole run.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// How many of `total` photons this shard traces.
    pub fn len(&self, total: u64) -> u64 {
        let (i, n) = (self.index as u64, self.count as u64);
        if total <= i {
            0
        } else {
            (total - i).div_ceil(n)
        }
    }

    /// The global number of this shard's `j`-th photon.
    pub fn global(&self, j: u64) -> u64 {
        self.index as u64 + j * self.count as u64
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard `{s}` is not of the form I/N (e.g. 0/4)"))?;
        let index: u32 = i
            .trim()
            .parse()
            .map_err(|_| format!("shard index `{i}` is not a number"))?;
        let count: u32 = n
            .trim()
            .parse()
            .map_err(|_| format!("shard count `{n}` is not a number"))?;
        if count == 0 {
            return Err("shard count must be at least 1".into());
        }
        if index >= count {
            return Err(format!(
                "shard index {index} out of range: shards are numbered 0 to {}",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Split `total` photons into contiguous ranges in proportion to `weights` (light powers).
/// Ranges cover 0..total exactly; a zero weight gets an empty range.
pub fn split(total: u64, weights: &[f64]) -> Vec<Range<u64>> {
    let sum: f64 = weights.iter().filter(|w| w.is_finite() && **w > 0.0).sum();
    let mut out = Vec::with_capacity(weights.len());
    let mut acc = 0.0;
    let mut start = 0u64;
    for (i, &w) in weights.iter().enumerate() {
        let w = if w.is_finite() && w > 0.0 { w } else { 0.0 };
        acc += w;
        let end = if sum <= 0.0 {
            0
        } else if i + 1 == weights.len() || acc >= sum {
            total
        } else {
            ((acc / sum) * total as f64).round() as u64
        };
        let end = end.clamp(start, total);
        out.push(start..end);
        start = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_sequence() {
        for total in [0u64, 1, 2, 7, 1000, 10_007] {
            for count in 1..6 {
                let mut seen = vec![0u8; total as usize];
                for index in 0..count {
                    let s = Shard { index, count };
                    for j in 0..s.len(total) {
                        seen[s.global(j) as usize] += 1;
                    }
                    assert!(s.len(total) == 0 || s.global(s.len(total) - 1) < total);
                }
                assert!(
                    seen.iter().all(|&c| c == 1),
                    "{total} photons, {count} shards"
                );
            }
        }
    }

    #[test]
    fn shard_parsing() {
        assert_eq!("2/3".parse(), Ok(Shard { index: 2, count: 3 }));
        assert!("3/3".parse::<Shard>().is_err());
        assert!("0/0".parse::<Shard>().is_err());
        assert!("1".parse::<Shard>().is_err());
        assert!("a/2".parse::<Shard>().is_err());
    }

    #[test]
    fn split_is_proportional_and_exact() {
        let r = split(1000, &[1.0, 3.0, 0.0, 1.0]);
        assert_eq!(r, vec![0..200, 200..800, 800..800, 800..1000]);
        let r = split(10, &[0.0, 0.0]);
        assert_eq!(r, vec![0..0, 0..0]);
        let r = split(7, &[5.0]);
        assert_eq!(r, vec![0..7]);
    }
}
