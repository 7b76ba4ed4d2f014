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
/// Ranges cover 0..total exactly; a zero weight gets an empty range. Every positive weight gets
/// at least one photon when there are as many photons as positive weights (taken from the
/// largest share): a light whose share rounds to 0 would otherwise vanish from the map, and
/// since each light's photons are normalised by their own count the extra photon biases
/// nothing. With fewer photons than that, the strongest lights get one each and the others
/// none (the run's statistics and warnings say so).
pub fn split(total: u64, weights: &[f64]) -> Vec<Range<u64>> {
    let w: Vec<f64> = weights
        .iter()
        .map(|&w| if w.is_finite() && w > 0.0 { w } else { 0.0 })
        .collect();
    let sum: f64 = w.iter().sum();
    let mut by_power: Vec<usize> = (0..w.len()).filter(|&i| w[i] > 0.0).collect();
    by_power.sort_by(|&a, &b| w[b].total_cmp(&w[a]));
    let mut counts = vec![0u64; w.len()];
    if total < by_power.len() as u64 {
        for &i in by_power.iter().take(total as usize) {
            counts[i] = 1;
        }
    } else if sum > 0.0 {
        // Proportional shares by rounding the cumulative share, so they add up to `total`.
        let (mut acc, mut start) = (0.0, 0u64);
        for (i, &x) in w.iter().enumerate() {
            acc += x;
            let end = if i + 1 == w.len() || acc >= sum {
                total
            } else {
                ((acc / sum) * total as f64).round() as u64
            };
            let end = end.clamp(start, total);
            counts[i] = end - start;
            start = end;
        }
        // Shares rounded to 0: one photon each from the largest share (which has at least
        // two, as the positive weights hold all `total >= by_power.len()` photons).
        for &i in &by_power {
            if counts[i] == 0 {
                let largest = (0..w.len()).max_by_key(|&j| counts[j]).unwrap_or(i);
                counts[largest] -= 1;
                counts[i] = 1;
            }
        }
    }
    let mut start = 0u64;
    counts
        .iter()
        .map(|&n| {
            let r = start..start + n;
            start += n;
            r
        })
        .collect()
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

    #[test]
    fn every_light_with_power_gets_a_photon_when_there_are_enough() {
        // Shares of 0.1 and 0.0001 photons would round to none.
        assert_eq!(split(100, &[1.0, 1e-3]), vec![0..99, 99..100]);
        assert_eq!(
            split(10, &[1e-6, 1.0, 0.0, 1e-9]),
            vec![0..1, 1..9, 9..9, 9..10]
        );
        assert_eq!(split(3, &[1e-9, 1.0, 1e-9]), vec![0..1, 1..2, 2..3]);
        // Fewer photons than lights: as many lights as photons get one, the strongest first.
        assert_eq!(split(1, &[1.0, 2.0]), vec![0..0, 0..1]);
        assert_eq!(split(2, &[3.0, 1.0, 2.0]), vec![0..1, 1..1, 1..2]);
        assert_eq!(split(0, &[1.0, 1.0]), vec![0..0, 0..0]);
        // Ranges always cover 0..total exactly, in order.
        for total in [0u64, 1, 2, 5, 17, 1000] {
            for w in [vec![1.0, 1e-7, 1e-7, 5.0], vec![0.0, 1e-12], vec![2.0; 9]] {
                let r = split(total, &w);
                assert_eq!(r.len(), w.len());
                assert_eq!(r.first().unwrap().start, 0);
                assert_eq!(r.last().unwrap().end, total);
                for k in 1..r.len() {
                    assert_eq!(r[k - 1].end, r[k].start);
                }
                let positive = w.iter().filter(|&&x| x > 0.0).count() as u64;
                for (range, &x) in r.iter().zip(&w) {
                    if x > 0.0 && total >= positive {
                        assert!(!range.is_empty(), "{total} {w:?}: {r:?}");
                    }
                    if x <= 0.0 {
                        assert!(range.is_empty());
                    }
                }
            }
        }
    }
}
