//! Fractional Brownian motion (fBm) over 2D gradient noise, with its exact gradient.
//!
//! Only additions, multiplications, divisions and `floor` are used (no libm), so every value
//! is the same on every IEEE 754 machine and the generated scenes reproduce byte for byte.

use std::f64::consts::FRAC_1_SQRT_2;

use glam::DVec2;

/// Gradient noise (Perlin's, with quintic fade) on the integer lattice: zero at every lattice
/// point, in about [-1, 1], returned with its gradient.
pub fn gradient_noise(p: DVec2, seed: u64) -> (f64, DVec2) {
    let (xi, zi) = (p.x.floor(), p.y.floor());
    let f = p - DVec2::new(xi, zi);
    let (i, j) = (xi as i64, zi as i64);
    let g = |di: i64, dj: i64| gradient(hash(i + di, j + dj, seed));
    let (ga, gb, gc, gd) = (g(0, 0), g(1, 0), g(0, 1), g(1, 1));
    let va = ga.dot(f);
    let vb = gb.dot(f - DVec2::new(1.0, 0.0));
    let vc = gc.dot(f - DVec2::new(0.0, 1.0));
    let vd = gd.dot(f - DVec2::new(1.0, 1.0));
    let (u, du) = fade(f.x);
    let (v, dv) = fade(f.y);
    let k = va - vb - vc + vd;
    let value = va + u * (vb - va) + v * (vc - va) + u * v * k;
    // d/dp of each corner's term is its gradient; the fades vary along x and z only.
    let dk = ga - gb - gc + gd;
    let grad = ga
        + u * (gb - ga)
        + v * (gc - ga)
        + u * v * dk
        + DVec2::new(du * ((vb - va) + v * k), dv * ((vc - va) + u * k));
    (value, grad)
}

/// 6t^5 - 15t^4 + 10t^3 and its derivative: C2 across cells, so the surface's normals are
/// continuous and its curvature too.
fn fade(t: f64) -> (f64, f64) {
    let s = t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let ds = 30.0 * t * t * (t * (t - 2.0) + 1.0);
    (s, ds)
}

/// One of eight unit directions, picked by the hash.
fn gradient(h: u64) -> DVec2 {
    const S: f64 = FRAC_1_SQRT_2;
    const G: [DVec2; 8] = [
        DVec2::new(1.0, 0.0),
        DVec2::new(-1.0, 0.0),
        DVec2::new(0.0, 1.0),
        DVec2::new(0.0, -1.0),
        DVec2::new(S, S),
        DVec2::new(-S, S),
        DVec2::new(S, -S),
        DVec2::new(-S, -S),
    ];
    G[(h >> 61) as usize]
}

/// SplitMix64's finaliser over the lattice point and the seed.
fn hash(i: i64, j: i64, seed: u64) -> u64 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ seed.wrapping_mul(0x1656_67B1_9E37_79F9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// fBm: `octaves` layers of gradient noise, the first of wavelength 1 / `frequency` and
/// amplitude `amplitude`, each next one `lacunarity` times finer and `gain` times weaker, and
/// turned by a fixed rotation (so the lattices of the octaves do not line up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fbm {
    pub octaves: u32,
    pub frequency: f64,
    pub amplitude: f64,
    pub lacunarity: f64,
    pub gain: f64,
    pub seed: u64,
}

impl Fbm {
    /// The value at `p` and its gradient.
    pub fn eval(&self, p: DVec2) -> (f64, DVec2) {
        // A rotation by atan(3/4), exact in its entries' ratios.
        let turn = |q: DVec2| DVec2::new(0.8 * q.x - 0.6 * q.y, 0.6 * q.x + 0.8 * q.y);
        let turn_back = |q: DVec2| DVec2::new(0.8 * q.x + 0.6 * q.y, -0.6 * q.x + 0.8 * q.y);
        let (mut value, mut grad) = (0.0, DVec2::ZERO);
        let (mut f, mut a) = (self.frequency, self.amplitude);
        // q = R^o p f: the rotation is applied once per octave, and the gradient is rotated
        // back by the transposes in reverse order.
        let mut q = p;
        for o in 0..self.octaves {
            let (n, mut dn) = gradient_noise(q * f, self.seed.wrapping_add(o as u64));
            for _ in 0..o {
                dn = turn_back(dn);
            }
            value += a * n;
            grad += a * f * dn;
            q = turn(q);
            f *= self.lacunarity;
            a *= self.gain;
        }
        (value, grad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_on_the_lattice_bounded_and_continuous() {
        for i in -3..3 {
            for j in -3..3 {
                let (v, _) = gradient_noise(DVec2::new(i as f64, j as f64), 7);
                assert_eq!(v, 0.0);
            }
        }
        let mut s = 0.0f64;
        for k in 0..10_000 {
            let p = DVec2::new(k as f64 * 0.0137 - 50.0, k as f64 * 0.0291 - 80.0);
            let (v, _) = gradient_noise(p, 3);
            assert!(v.abs() <= 1.0, "{v}");
            s += v * v;
        }
        // Not constant: a real noise.
        assert!(s / 10_000.0 > 0.01);
        // Continuous across a cell boundary.
        let a = gradient_noise(DVec2::new(2.0 - 1e-9, 0.3), 1).0;
        let b = gradient_noise(DVec2::new(2.0 + 1e-9, 0.3), 1).0;
        assert!((a - b).abs() < 1e-8);
    }

    /// The analytic gradient agrees with central differences, for the noise and the fBm.
    #[test]
    fn gradient_matches_finite_differences() {
        let fbm = Fbm {
            octaves: 6,
            frequency: 0.7,
            amplitude: 0.05,
            lacunarity: 2.0,
            gain: 0.5,
            seed: 11,
        };
        let h = 1e-6;
        let check = |f: &dyn Fn(DVec2) -> (f64, DVec2), p: DVec2| {
            let (_, g) = f(p);
            let dx = (f(p + DVec2::X * h).0 - f(p - DVec2::X * h).0) / (2.0 * h);
            let dz = (f(p + DVec2::Y * h).0 - f(p - DVec2::Y * h).0) / (2.0 * h);
            let scale = 1.0 + g.length();
            assert!((g.x - dx).abs() < 1e-5 * scale, "{g} vs {dx}, {dz}");
            assert!((g.y - dz).abs() < 1e-5 * scale, "{g} vs {dx}, {dz}");
        };
        for k in 0..200 {
            let p = DVec2::new(k as f64 * 0.173 - 17.0, k as f64 * -0.0931 + 4.0);
            check(&|p| gradient_noise(p, 5), p);
            check(&|p| fbm.eval(p), p);
        }
    }
}
