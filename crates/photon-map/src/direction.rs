//! The incoming direction as two bytes: polar angle theta (from +z) and azimuth phi, each
//! quantised to 256 steps and decoded through precomputed cos/sin tables (Jensen's scheme).
//!
//! Decoding returns the centre of the cell, so the angular error is at most about half the
//! cell diagonal: |d_theta| <= pi/512, |d_phi| * sin(theta) <= pi/256, about 0.79 degrees;
//! the test below measures it over the whole sphere and asserts <= 0.8 degrees.
//!
//! Encoding finds the cell by comparing with the cells' edges (cosines of the theta edges;
//! for phi, tangents of the edges within an octant) instead of calling `acos` and `atan2`:
//! the libm calls were about 4% of the photon tracer's time on `ring`. The cell is the one
//! `floor(theta * 256 / pi)` and `floor((phi + pi) * 128 / pi)` give in exact arithmetic, up to
//! the f32 rounding of the edges and of one ratio.

use std::f32::consts::PI;
use std::sync::LazyLock;

use glam::Vec3;

struct Tables {
    cos_theta: [f32; 256],
    sin_theta: [f32; 256],
    cos_phi: [f32; 256],
    sin_phi: [f32; 256],
}

/// The cells' edges, rounded to f32 (rounding keeps their order), and where to start
/// counting them from a bucket of the value compared with them.
struct Edges {
    /// cos(k pi / 256) for k = 1 to 255 at index k, decreasing; +infinity at index 0,
    /// -infinity at 256.
    cos_theta: [f32; 257],
    /// tan(j pi / 128) for j = 0 to 32 (0 to 1: the edges of an octant of phi), increasing;
    /// +infinity beyond.
    tan_phi: [f32; 64],
    /// Per bucket of z (`THETA_BUCKETS` over [-1, 1], from z = 1 down): the edges of
    /// `cos_theta` above the bucket (a count no z in it is below).
    theta_start: [u8; THETA_BUCKETS],
    /// Per bucket of r (`PHI_BUCKETS` over [0, 1]): the edges of `tan_phi` (past the first)
    /// below the bucket.
    phi_start: [u8; PHI_BUCKETS],
}

/// Buckets of z: 2 / 1024 wide, so that no bucket holds more than two theta edges but those
/// within 4.6 degrees of the poles (the edges are pi / 256 apart in theta).
const THETA_BUCKETS: usize = 1024;
/// Buckets of r: 1 / 256 wide, under the tangents' least spacing (pi / 128).
const PHI_BUCKETS: usize = 256;

static EDGES: LazyLock<Edges> = LazyLock::new(|| {
    let mut e = Edges {
        cos_theta: [f32::INFINITY; 257],
        tan_phi: [f32::INFINITY; 64],
        theta_start: [0; THETA_BUCKETS],
        phi_start: [0; PHI_BUCKETS],
    };
    for k in 1..256 {
        e.cos_theta[k] = (k as f64 * std::f64::consts::PI / 256.0).cos() as f32;
    }
    e.cos_theta[256] = f32::NEG_INFINITY;
    for j in 0..=32 {
        e.tan_phi[j] = (j as f64 * std::f64::consts::PI / 128.0).tan() as f32;
    }
    // Exact ends: tan(pi / 4) in f64 is 0.9999999999999999.
    e.tan_phi[32] = 1.0;
    // The starts are counted at the bucket's end widened by 1e-6, far more than the rounding
    // of the bucket's index (below 1e-7 in z or r), so no value in a bucket is past its
    // start's edges: counting on from there finds the binary search's count.
    for (b, start) in e.theta_start.iter_mut().enumerate() {
        let top = 1.0 - b as f64 * 2.0 / THETA_BUCKETS as f64 + 1e-6;
        *start = (1..256).filter(|&k| e.cos_theta[k] as f64 >= top).count() as u8;
    }
    for (b, start) in e.phi_start.iter_mut().enumerate() {
        let bottom = b as f64 / PHI_BUCKETS as f64 - 1e-6;
        *start = (1..=32).filter(|&j| (e.tan_phi[j] as f64) < bottom).count() as u8;
    }
    e
});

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
    if !(d.is_finite() && (d.x != 0.0 || d.y != 0.0)) {
        // The poles (where atan2's signed zeros decide phi) and non-finite input.
        return encode_direction_libm(d);
    }
    let e = &*EDGES;
    (theta_cell(e, d.z), phi_cell(e, d.x, d.y))
}

/// The theta cell of `z` = cos(theta): the number of edges k pi / 256 (k from 1 to 255) that
/// theta is at or past, i.e. of edge cosines at or above z (a binary search: they decrease).
///
/// Counted on from the start of z's bucket: two steps without a branch (a bucket holds at most
/// two edges away from the poles), then one by one near the poles. A binary search over the
/// 255 edges, eight dependent steps, was half of the encoding's time.
#[inline]
fn theta_cell(e: &Edges, z: f32) -> u8 {
    // `as` saturates: z = 1 and above (or NaN) go to bucket 0, the rest is clamped.
    let b = (((1.0 - z) * (THETA_BUCKETS as f32 / 2.0)) as usize).min(THETA_BUCKETS - 1);
    let mut k = e.theta_start[b] as usize;
    k += (e.cos_theta[k + 1] >= z) as usize;
    k += (e.cos_theta[k + 1] >= z) as usize;
    // cos_theta[256] is -infinity: the count stops at 255.
    while e.cos_theta[k + 1] >= z {
        k += 1;
    }
    k as u8
}

/// The edges among `tan_phi[1..=32]` below `r` in [0, 1] (`or_at`: or at it), counted on
/// from the start of r's bucket (at most one edge a bucket).
#[inline]
fn phi_edges(e: &Edges, r: f32, or_at: bool) -> u32 {
    let b = ((r * PHI_BUCKETS as f32) as usize).min(PHI_BUCKETS - 1);
    let mut j = e.phi_start[b] as usize;
    let below = |t: f32| t < r || (or_at && t == r);
    j += below(e.tan_phi[j + 1]) as usize;
    // tan_phi[33] is +infinity: the count stops at 32.
    while below(e.tan_phi[j + 1]) {
        j += 1;
    }
    j as u32
}

/// The phi cell of the azimuth of (x, y), not both zero: `floor((phi + pi) / (pi / 128))`
/// mod 256, where phi + pi is the angle of (-x, -y) in [0, 2 pi). That angle is reduced to
/// its quadrant (64 cells each) and to the angle beta = atan(r), r in [0, 1], from the
/// quadrant's nearer side; the cells within the quadrant are then counted from the edges'
/// tangents.
#[inline]
fn phi_cell(e: &Edges, x: f32, y: f32) -> u8 {
    let (px, py) = (-x, -y);
    // Rotated into the first quadrant (a >= 0, b >= 0), by quarter turns.
    let (quadrant, a, b) = match (px >= 0.0, py >= 0.0) {
        (true, true) => (0u32, px, py),
        (false, true) => (1, py, -px),
        (false, false) => (2, -px, -py),
        (true, false) => (3, -py, px),
    };
    let within = if b <= a {
        // Angle beta = atan(b / a) from the quadrant's start: cells floor(beta / w), the
        // edges j w (j from 1 to 32) at or below beta.
        phi_edges(e, b / a, true)
    } else {
        // Angle pi / 2 - beta, beta = atan(a / b): cells 64 - ceil(beta / w), the edges j w
        // (j from 0 to 31) strictly below beta.
        let r = a / b;
        64 - ((e.tan_phi[0] < r) as u32 + phi_edges(e, r, false))
    };
    ((quadrant * 64 + within) & 255) as u8
}

/// [`encode_direction`] through `acos` and `atan2` in f32, as it was computed before the
/// edge tables (and still is at the poles and for non-finite input).
fn encode_direction_libm(d: Vec3) -> (u8, u8) {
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

    /// The counts by binary search over the edges (how they were found before the buckets).
    fn theta_cell_searched(e: &Edges, z: f32) -> u8 {
        let mut k = 0;
        for step in [128, 64, 32, 16, 8, 4, 2, 1] {
            if e.cos_theta[k + step] >= z {
                k += step;
            }
        }
        k as u8
    }

    fn phi_edges_searched(e: &Edges, r: f32, or_at: bool) -> u32 {
        let mut j = 0;
        for step in [32, 16, 8, 4, 2, 1] {
            let t = e.tan_phi[j + step];
            if t < r || (or_at && t == r) {
                j += step;
            }
        }
        j as u32
    }

    /// The bucketed counts are the binary search's: on a fine grid, at every edge and one and
    /// two f32 steps either side of it, and beyond the ends.
    #[test]
    fn bucketed_counts_are_the_searched_ones() {
        let e = &*EDGES;
        let near = |x: f32| {
            let (up, down) = (x.next_up(), x.next_down());
            [x, up, up.next_up(), down, down.next_down()]
        };
        let mut zs: Vec<f32> = (0..=200_000).map(|i| 1.0 - i as f32 * 1e-5).collect();
        zs.extend(e.cos_theta[1..256].iter().flat_map(|&c| near(c)));
        zs.extend(
            [1.0, -1.0, 1.5, -1.5, 0.0, -0.0]
                .iter()
                .flat_map(|&z| near(z)),
        );
        for z in zs {
            assert_eq!(theta_cell(e, z), theta_cell_searched(e, z), "z = {z:e}");
        }
        let mut rs: Vec<f32> = (0..=100_000).map(|i| i as f32 * 1e-5).collect();
        rs.extend(e.tan_phi[0..=32].iter().flat_map(|&t| near(t)));
        for r in rs.into_iter().filter(|r| (0.0..=1.0).contains(r)) {
            for or_at in [false, true] {
                assert_eq!(
                    phi_edges(e, r, or_at),
                    phi_edges_searched(e, r, or_at),
                    "r = {r:e}, {or_at}"
                );
            }
        }
    }

    /// The cells in exact arithmetic (f64 angles of the f32 input), and how far the input is
    /// from the nearest theta edge (in cos theta) and phi edge (in radians).
    fn exact_cells(d: Vec3) -> ((u8, u8), f64, f64) {
        use std::f64::consts::PI;
        let (x, y, z) = (d.x as f64, d.y as f64, (d.z as f64).clamp(-1.0, 1.0));
        let theta = z.acos();
        let psi = (-y).atan2(-x).rem_euclid(2.0 * PI);
        let t = ((theta * 256.0 / PI).floor() as u32).min(255) as u8;
        let p = ((psi * 128.0 / PI).floor() as u32 & 255) as u8;
        let dz = (0..=256)
            .map(|k| (z - (k as f64 * PI / 256.0).cos()).abs())
            .fold(f64::INFINITY, f64::min);
        let w = PI / 128.0;
        let dpsi = (psi - (psi / w).round() * w).abs();
        ((t, p), dz, dpsi)
    }

    /// Directions over the whole sphere: a Fibonacci sphere, points on and near the phi
    /// edges, the seam and the axes' planes.
    fn directions() -> Vec<Vec3> {
        let mut out = Vec::new();
        let n = 300_000;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        for i in 0..n {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            out.push(Vec3::new(
                (r * a.cos()) as f32,
                (r * a.sin()) as f32,
                z as f32,
            ));
        }
        for j in 0..256 {
            for off in [-1e-5, 0.0, 1e-5] {
                let a = j as f64 * std::f64::consts::PI / 128.0 + off;
                for z in [-0.7, 0.0, 0.3, 0.999] {
                    let r = (1.0f64 - z * z).sqrt();
                    out.push(Vec3::new(
                        (r * a.cos()) as f32,
                        (r * a.sin()) as f32,
                        z as f32,
                    ));
                }
            }
        }
        for v in [1.0f32, -1.0, 0.5, -0.25] {
            for z in [0.0f32, 0.5, -0.9] {
                out.extend([
                    Vec3::new(v, 0.0, z),
                    Vec3::new(v, -0.0, z),
                    Vec3::new(0.0, v, z),
                    Vec3::new(-0.0, v, z),
                    Vec3::new(v, v, z),
                    Vec3::new(v, -v, z),
                ]);
            }
        }
        out
    }

    /// The edge tables give the exact cell except within rounding of an edge, where they
    /// give a neighbour; the libm formula, used before, agrees with them but for such cases.
    #[test]
    fn cells_are_the_exact_ones_but_at_the_edges_and_match_the_libm_formula() {
        let (mut theta_edge, mut phi_edge, mut differ) = (0, 0, 0);
        let all = directions();
        for &d in &all {
            let (t, p) = encode_direction(d);
            let ((et, ep), dz, dpsi) = exact_cells(d);
            if t != et {
                assert!(
                    dz < 2e-7 && t.abs_diff(et) == 1,
                    "{d}: theta cell {t}, exact {et}"
                );
                theta_edge += 1;
            }
            if p != ep {
                let neighbours = p.wrapping_sub(ep) == 1 || ep.wrapping_sub(p) == 1;
                assert!(dpsi < 1e-6 && neighbours, "{d}: phi cell {p}, exact {ep}");
                phi_edge += 1;
            }
            let (lt, lp) = encode_direction_libm(d);
            if (lt, lp) != (t, p) {
                assert!(
                    dz < 2e-7 || dpsi < 1e-6,
                    "{d}: libm ({lt}, {lp}), tables ({t}, {p})"
                );
                differ += 1;
            }
        }
        // Rare outside the points put on the edges on purpose (3 x 256 x 4 of them).
        assert!(differ < 3000, "{differ} of {} differ from libm", all.len());
        eprintln!("{theta_edge} theta and {phi_edge} phi cells at an edge, {differ} not libm's");
    }

    #[test]
    fn non_finite_input_does_not_panic() {
        let (t, p) = encode_direction(Vec3::splat(f32::NAN));
        assert!(decode_direction(t, p).is_finite());
    }
}
