//! The incoming direction as two bytes: polar angle theta (from +z) and azimuth phi, each
//! quantised to 256 steps and decoded through precomputed cos/sin tables (Jensen's scheme).
//!
//! Decoding returns the centre of the cell, so the angular error is at most about half the
//! cell diagonal: |d_theta| <= pi/512, |d_phi| * sin(theta) <= pi/256, about 0.79 degrees;
//! the test below measures it over the whole sphere and asserts <= 0.8 degrees.

use std::f32::consts::PI;
use std::sync::LazyLock;

use glam::Vec3;

struct Tables {
    cos_theta: [f32; 256],
    sin_theta: [f32; 256],
    cos_phi: [f32; 256],
    sin_phi: [f32; 256],
}

static TABLES: LazyLock<Tables> = LazyLock::new(|| {
    let mut t = Tables {
        cos_theta: [0.0; 256],
        sin_theta: [0.0; 256],
        cos_phi: [0.0; 256],
        sin_phi: [0.0; 256],
    };
    for i in 0..256 {
        // Cell centres, in f64 so the tables are correctly rounded.
        let theta = (i as f64 + 0.5) * std::f64::consts::PI / 256.0;
        let phi = (i as f64 + 0.5) * std::f64::consts::TAU / 256.0 - std::f64::consts::PI;
        t.cos_theta[i] = theta.cos() as f32;
        t.sin_theta[i] = theta.sin() as f32;
        t.cos_phi[i] = phi.cos() as f32;
        t.sin_phi[i] = phi.sin() as f32;
    }
    t
});

/// Quantises a unit vector to (theta, phi) bytes. Non-finite input gives some valid bytes.
pub fn encode_direction(d: Vec3) -> (u8, u8) {
    let theta = d.z.clamp(-1.0, 1.0).acos();
    let phi = d.y.atan2(d.x);
    // `as u8` saturates (and maps NaN to 0); phi = +pi wraps to the -pi cell.
    let t = (theta * (256.0 / PI)) as u32;
    let p = ((phi + PI) * (256.0 / (2.0 * PI))) as u32;
    (t.min(255) as u8, (p & 255) as u8)
}

/// The unit vector at the centre of the (theta, phi) cell.
pub fn decode_direction(theta: u8, phi: u8) -> Vec3 {
    let t = &*TABLES;
    let (st, ct) = (t.sin_theta[theta as usize], t.cos_theta[theta as usize]);
    Vec3::new(
        st * t.cos_phi[phi as usize],
        st * t.sin_phi[phi as usize],
        ct,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn angle_deg(a: Vec3, b: Vec3) -> f64 {
        let (a, b) = (a.as_dvec3(), b.as_dvec3());
        a.cross(b).length().atan2(a.dot(b)).to_degrees()
    }

    #[test]
    fn angular_error_over_the_whole_sphere_is_below_0_8_degrees() {
        // A dense Fibonacci sphere plus the poles and the phi seam.
        let n = 400_000;
        let mut worst = 0.0f64;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let mut check = |d: Vec3| {
            let (t, p) = encode_direction(d);
            let e = decode_direction(t, p);
            assert!((e.length() - 1.0).abs() < 1e-6);
            worst = worst.max(angle_deg(d, e));
        };
        for i in 0..n {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            check(Vec3::new(
                (r * a.cos()) as f32,
                (r * a.sin()) as f32,
                z as f32,
            ));
        }
        for d in [Vec3::Z, -Vec3::Z, Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y] {
            check(d);
        }
        for i in 0..1000 {
            let z = -1.0 + 2.0 * i as f32 / 999.0;
            let r = (1.0 - z * z).max(0.0).sqrt();
            check(Vec3::new(-r, 0.0, z)); // phi = pi
            check(Vec3::new(-r, -1e-7, z).normalize()); // phi just above -pi
        }
        eprintln!("worst angular error: {worst} degrees");
        assert!(worst <= 0.8, "worst angular error {worst} degrees");
        // Also not trivially small: the cells really are about 0.7 x 1.4 degrees.
        assert!(worst > 0.5, "worst angular error {worst} degrees");
    }

    #[test]
    fn non_finite_input_does_not_panic() {
        let (t, p) = encode_direction(Vec3::splat(f32::NAN));
        assert!(decode_direction(t, p).is_finite());
    }
}
