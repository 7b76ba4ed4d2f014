//! Pixel sampling: stratified jittered sub-pixel positions (the paper's 4 samples per pixel)
//! from a small counter-seeded generator, so an image is the same whatever the thread count.

/// PCG32 (O'Neill): small, fast, good enough for jittering sample positions.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

impl Rng {
    /// A generator for one stream, e.g. one pixel of one pass of one view.
    pub fn new(seed: u64, stream: u64) -> Rng {
        let mut rng = Rng {
            state: 0,
            inc: (splitmix(stream) << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(splitmix(seed));
        rng.next_u32();
        rng
    }

    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// `k` sub-pixel offsets in [0,1)^2, stratified: a jittered grid when `k` is a perfect square,
/// otherwise N-rooks (Latin hypercube: one sample in every row and every column of a k x k grid),
/// so both projections stay stratified whatever `k` is.
pub fn stratified(k: usize, rng: &mut Rng, out: &mut Vec<(f32, f32)>) {
    out.clear();
    if k == 0 {
        return;
    }
    let side = (k as f64).sqrt().round() as usize;
    if side * side == k {
        let inv = 1.0 / side as f32;
        for j in 0..side {
            for i in 0..side {
                let x = (i as f32 + rng.next_f32()) * inv;
                let y = (j as f32 + rng.next_f32()) * inv;
                out.push((x.min(ONE_MINUS), y.min(ONE_MINUS)));
            }
        }
    } else {
        let inv = 1.0 / k as f32;
        for i in 0..k {
            let x = (i as f32 + rng.next_f32()) * inv;
            out.push((x.min(ONE_MINUS), 0.0));
        }
        // Shuffle the row strata over the columns (Fisher-Yates).
        let mut rows: Vec<usize> = (0..k).collect();
        for i in (1..k).rev() {
            let j = (rng.next_u32() as usize) % (i + 1);
            rows.swap(i, j);
        }
        for (s, &row) in out.iter_mut().zip(&rows) {
            s.1 = ((row as f32 + rng.next_f32()) * inv).min(ONE_MINUS);
        }
    }
}

const ONE_MINUS: f32 = 1.0 - f32::EPSILON;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_in_unit_interval() {
        let mut rng = Rng::new(7, 3);
        let n = 100_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let u = rng.next_f32();
            assert!((0.0..1.0).contains(&u));
            sum += u as f64;
        }
        assert!((sum / n as f64 - 0.5).abs() < 0.01);
    }

    #[test]
    fn streams_differ() {
        let a: Vec<u32> = {
            let mut r = Rng::new(1, 0);
            (0..8).map(|_| r.next_u32()).collect()
        };
        let b: Vec<u32> = {
            let mut r = Rng::new(1, 1);
            (0..8).map(|_| r.next_u32()).collect()
        };
        assert_ne!(a, b);
    }

    fn check_strata(k: usize) {
        let mut rng = Rng::new(42, k as u64);
        let mut s = Vec::new();
        stratified(k, &mut rng, &mut s);
        assert_eq!(s.len(), k);
        let side = (k as f64).sqrt().round() as usize;
        if side * side == k {
            let mut cells = vec![0; k];
            for &(x, y) in &s {
                cells[(y * side as f32) as usize * side + (x * side as f32) as usize] += 1;
            }
            assert!(cells.iter().all(|&c| c == 1), "k {k}: {cells:?}");
        } else {
            let mut cols = vec![0; k];
            let mut rows = vec![0; k];
            for &(x, y) in &s {
                cols[(x * k as f32) as usize] += 1;
                rows[(y * k as f32) as usize] += 1;
            }
            assert!(cols.iter().chain(&rows).all(|&c| c == 1), "k {k}");
        }
    }

    #[test]
    fn every_stratum_gets_one_sample() {
        for k in [1, 2, 3, 4, 5, 7, 9, 16, 17] {
            check_strata(k);
        }
    }
}
