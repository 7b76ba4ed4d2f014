//! The cognac scene's sand: a fractal (fBm) heightfield over 4 x 4 m with the surface's own
//! normals and a sand colour that varies, as vertex colours.
//!
//! The glass stands at the origin, where the sand is pressed flat: level inside
//! [`FLAT_RADIUS`], blended smoothly back into the dunes by [`BLEND_RADIUS`].
//!
//! The grid is regular in topology but graded: its lines are closer together near the centre,
//! where the glass stands and the caustic falls (a quarter of the mean spacing there, 2.5 times
//! it at the edges), so the close-up views see the fine octaves. The surface is the same
//! function at every `cells` count; only its sampling changes.

use glam::{DVec2, DVec3};

use crate::noise::Fbm;
use crate::shapes::Mesh;

/// Half the side of the square, metres.
pub const HALF: f64 = 2.0;

/// Cells per side of the committed scene: 2 x 256^2 = 131072 triangles.
pub const CELLS: u32 = 256;

/// Relative grid spacing at the centre (the grading s(t) = a t + (1 - a) t^3 has slope a at
/// 0 and 3 - 2a at the edges).
const GRADING: f64 = 0.25;

/// The dunes and ripples: wavelengths from 2 m down to 1.6 cm. The gain keeps the slopes
/// of the finer octaves smaller than the coarser ones' (a rough but walkable surface).
const HEIGHT: Fbm = Fbm {
    octaves: 8,
    frequency: 0.5,
    amplitude: 0.035,
    lacunarity: 2.0,
    gain: 0.55,
    seed: 0x5A4D,
};

/// Patches of lighter and darker sand.
const TONE: Fbm = Fbm {
    octaves: 5,
    frequency: 1.5,
    amplitude: 1.0,
    lacunarity: 2.1,
    gain: 0.55,
    seed: 0x70AE,
};

/// Fine grain: speckles a few millimetres across.
const GRAIN: Fbm = Fbm {
    octaves: 2,
    frequency: 60.0,
    amplitude: 1.0,
    lacunarity: 2.3,
    gain: 0.6,
    seed: 0x6A1A,
};

/// Mean sand albedo, linear RGB (sRGB about (200, 176, 128)).
const SAND: DVec3 = DVec3::new(0.58, 0.43, 0.22);

/// Radius of the level patch under the glass (its foot's radius, 3.8 cm, and a margin).
pub const FLAT_RADIUS: f64 = 0.042;
/// Radius where the sand is back to the undisturbed dunes.
pub const BLEND_RADIUS: f64 = 0.1;

/// The undisturbed sand's height at (x, z) and its gradient.
fn dunes(x: f64, z: f64) -> (f64, DVec2) {
    HEIGHT.eval(DVec2::new(x, z))
}

/// The height of the level patch under the glass: the undisturbed sand's mean over it.
pub fn level() -> f64 {
    let steps = 32;
    let (mut sum, mut n) = (0.0, 0u32);
    for i in -steps..=steps {
        for j in -steps..=steps {
            let (x, z) = (
                FLAT_RADIUS * i as f64 / steps as f64,
                FLAT_RADIUS * j as f64 / steps as f64,
            );
            if x * x + z * z <= FLAT_RADIUS * FLAT_RADIUS {
                sum += dunes(x, z).0;
                n += 1;
            }
        }
    }
    sum / n as f64
}

/// The height of the sand at (x, z) and its gradient, given the [`level`] under the glass.
pub fn height(x: f64, z: f64, level: f64) -> (f64, DVec2) {
    let r = (x * x + z * z).sqrt();
    if r <= FLAT_RADIUS {
        return (level, DVec2::ZERO);
    }
    let (h, g) = dunes(x, z);
    if r >= BLEND_RADIUS {
        return (h, g);
    }
    // w rises from 0 to 1 with the quintic fade (C2: the normals and the shading are smooth).
    let t = (r - FLAT_RADIUS) / (BLEND_RADIUS - FLAT_RADIUS);
    let w = t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let dw = 30.0 * t * t * (t * (t - 2.0) + 1.0) / (BLEND_RADIUS - FLAT_RADIUS);
    let radial = DVec2::new(x, z) / r;
    (level + w * (h - level), w * g + (h - level) * dw * radial)
}

/// The sand's albedo at (x, z), linear RGB, each channel in (0, 1).
pub fn albedo(x: f64, z: f64) -> DVec3 {
    let p = DVec2::new(x, z);
    let tone = TONE.eval(p).0;
    let grain = GRAIN.eval(p).0;
    // Brighter and yellower where `tone` is high, darker and browner where low.
    let brightness = 1.0 + 0.28 * tone + 0.12 * grain;
    let warm = DVec3::new(0.03, 0.0, -0.035) * tone;
    (SAND * brightness + warm).clamp(DVec3::splat(0.02), DVec3::splat(0.95))
}

/// Grid coordinate `i` of `cells` along one side, in [-HALF, HALF], exact at both ends and at
/// the centre (for an even count).
fn grid(i: u32, cells: u32) -> f64 {
    let t = 2.0 * i as f64 / cells as f64 - 1.0;
    HALF * (GRADING * t + (1.0 - GRADING) * t * t * t)
}

/// The heightfield mesh, `cells` x `cells` quads split into two triangles each (along the
/// diagonal of the two the surface bends less over).
pub fn mesh(cells: u32) -> Mesh {
    assert!(cells >= 1);
    let n = cells as usize + 1;
    let mut m = Mesh {
        positions: Vec::with_capacity(n * n),
        normals: Vec::with_capacity(n * n),
        colors: Vec::with_capacity(n * n),
        indices: Vec::with_capacity(6 * cells as usize * cells as usize),
    };
    let mut y = Vec::with_capacity(n * n);
    let level = level();
    for i in 0..=cells {
        let z = grid(i, cells);
        for j in 0..=cells {
            let x = grid(j, cells);
            let (h, g) = height(x, z, level);
            m.vertex(DVec3::new(x, h, z), DVec3::new(-g.x, 1.0, -g.y));
            m.colors.push(albedo(x, z).as_vec3());
            y.push(h);
        }
    }
    let at = |i: usize, j: usize| (i * n + j) as u32;
    for i in 0..cells as usize {
        for j in 0..cells as usize {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
            // The diagonal whose midpoint height is nearer the other two corners' mean.
            let bend_ac = (y[a as usize] + y[c as usize]) - (y[b as usize] + y[d as usize]);
            if bend_ac.abs() <= 1e-15 || bend_ac < 0.0 {
                m.triangle(a, b, c);
                m.triangle(a, c, d);
            } else {
                m.triangle(a, b, d);
                m.triangle(b, c, d);
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_heightfield_covers_the_square_with_unit_upward_normals_and_sand_colours() {
        let m = mesh(32);
        assert_eq!(m.triangle_count(), 2 * 32 * 32);
        assert_eq!(m.colors.len(), m.positions.len());
        let lo = m.positions.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
        let hi = m
            .positions
            .iter()
            .fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
        assert_eq!((lo.x, lo.z, hi.x, hi.z), (-2.0, -2.0, 2.0, 2.0));
        // Dunes of centimetres, not metres.
        assert!(lo.y > -0.2 && hi.y < 0.2 && hi.y - lo.y > 0.02);
        for n in &m.normals {
            assert!((n.length() - 1.0).abs() < 1e-6 && n.y > 0.5);
        }
        for c in &m.colors {
            assert!(c.x > c.y && c.y > c.z && c.min_element() > 0.0 && c.max_element() < 1.0);
        }
        // Every triangle faces up.
        for t in m.indices.chunks(3) {
            let p = |k: usize| m.positions[t[k] as usize];
            assert!((p(1) - p(0)).cross(p(2) - p(0)).y > 0.0);
        }
        // The grid is finer at the centre than at the edges.
        assert!(grid(17, 32) - grid(16, 32) < 0.3 * (grid(32, 32) - grid(31, 32)));
        assert_eq!(grid(16, 32), 0.0);
    }

    #[test]
    fn level_under_the_glass_and_smoothly_back_to_the_dunes() {
        let level = level();
        assert_eq!(height(0.03, -0.02, level), (level, DVec2::ZERO));
        assert_eq!(height(0.3, 0.1, level), dunes(0.3, 0.1));
        // Continuous with a matching gradient across the blend's edges, and the gradient is
        // that of the height inside it.
        let h = 1e-7;
        for r in [
            FLAT_RADIUS,
            0.5 * (FLAT_RADIUS + BLEND_RADIUS),
            BLEND_RADIUS,
        ] {
            for (x, z) in [(r, 0.0), (0.6 * r, -0.8 * r)] {
                let (_, g) = height(x, z, level);
                let dx = (height(x + h, z, level).0 - height(x - h, z, level).0) / (2.0 * h);
                let dz = (height(x, z + h, level).0 - height(x, z - h, level).0) / (2.0 * h);
                assert!((g - DVec2::new(dx, dz)).length() < 1e-5, "{g} vs {dx} {dz}");
            }
        }
    }
}
