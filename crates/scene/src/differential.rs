//! Ray differentials (Igehy, "Tracing Ray Differentials", SIGGRAPH 1999): how a ray's origin and
//! unit direction change with the image coordinates x and y, carried from the camera to every
//! hit and through every mirror reflection and refraction (see [`crate::Branch::differential`]).
//! At a receiver they give the pixel's footprint: the parallelogram x + a dp/dx + b dp/dy,
//! |a|, |b| <= 1/2, on the tangent plane.

use glam::Vec3;

/// The derivatives of a ray with respect to the image coordinates (per pixel).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RayDifferential {
    /// d(origin)/dx and d(origin)/dy; at a hit, the derivatives of the hit point.
    pub dp: [Vec3; 2],
    /// d(unit direction)/dx and /dy.
    pub dd: [Vec3; 2],
}

impl RayDifferential {
    /// The differential of the hit point where the ray of unit direction `d` meets, at
    /// distance `t`, a surface whose plane there has unit normal `n` (the direction's
    /// derivatives are unchanged). None when the result is not finite (the ray grazes the
    /// plane).
    pub fn at_hit(&self, d: Vec3, t: f32, n: Vec3) -> Option<RayDifferential> {
        let dn = d.dot(n);
        let dp = [0, 1].map(|i| {
            let moved = self.dp[i] + t * self.dd[i];
            let dt = -moved.dot(n) / dn;
            moved + dt * d
        });
        let out = RayDifferential { dp, dd: self.dd };
        out.is_finite().then_some(out)
    }

    pub fn is_finite(&self) -> bool {
        self.dp.iter().chain(&self.dd).all(|v| v.is_finite())
    }

    /// The same differential for a pixel of `scale` times the size (e.g. one of k x k strata).
    pub fn scaled(&self, scale: f32) -> RayDifferential {
        RayDifferential {
            dp: self.dp.map(|v| v * scale),
            dd: self.dd.map(|v| v * scale),
        }
    }
}

/// The pixel's footprint on a receiver: the parallelogram x + a e[0] + b e[1], |a|, |b| <= 1/2
/// (e = the hit point's derivatives), with what a search and the in-or-out test need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    pub centre: Vec3,
    pub e: [Vec3; 2],
    /// |e[0] x e[1]|: the parallelogram's area.
    pub area: f32,
    /// Half the longer diagonal: the smallest ball around the centre holding the parallelogram.
    pub circumradius: f32,
    /// The inverse of the Gram matrix of e, for the coordinates (a, b) of a point.
    inverse_gram: [f32; 3],
}

impl Footprint {
    /// The footprint of a hit at `centre` with the differential `diff` of the hit point; None
    /// when it is degenerate or not finite.
    pub fn new(centre: Vec3, diff: &RayDifferential) -> Option<Footprint> {
        let [e0, e1] = diff.dp;
        let area = e0.cross(e1).length();
        let (g00, g01, g11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
        let det = g00 * g11 - g01 * g01;
        let circumradius = 0.5 * (e0 + e1).length().max((e0 - e1).length());
        if !(area > 0.0 && det > 0.0 && area.is_finite() && circumradius.is_finite()) {
            return None;
        }
        let inverse_gram = [g11 / det, -g01 / det, g00 / det];
        inverse_gram
            .iter()
            .all(|v| v.is_finite())
            .then_some(Footprint {
                centre,
                e: [e0, e1],
                area,
                circumradius,
                inverse_gram,
            })
    }

    /// The coordinates (a, b) of the projection of `q` on the parallelogram's plane.
    pub fn coordinates(&self, q: Vec3) -> (f32, f32) {
        let v = q - self.centre;
        let (r0, r1) = (v.dot(self.e[0]), v.dot(self.e[1]));
        let [i00, i01, i11] = self.inverse_gram;
        (i00 * r0 + i01 * r1, i01 * r0 + i11 * r1)
    }

    /// Whether `q` projects inside the parallelogram.
    pub fn contains(&self, q: Vec3) -> bool {
        let (a, b) = self.coordinates(q);
        a.abs() <= 0.5 && b.abs() <= 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transfer_to_a_plane_at_normal_incidence_spreads_with_distance() {
        // Rays from a point fanning out at 1e-3 rad per pixel meet the plane y = -2 straight
        // below: the footprint is a 2e-3 square.
        let diff = RayDifferential {
            dp: [Vec3::ZERO; 2],
            dd: [Vec3::X * 1e-3, Vec3::Z * 1e-3],
        };
        let hit = diff.at_hit(-Vec3::Y, 2.0, Vec3::Y).unwrap();
        assert!((hit.dp[0] - Vec3::X * 2e-3).length() < 1e-9);
        let f = Footprint::new(Vec3::ZERO, &hit).unwrap();
        assert!((f.area - 4e-6).abs() < 1e-11);
        assert!(f.contains(Vec3::new(0.99e-3, 0.0, -0.99e-3)));
        assert!(!f.contains(Vec3::new(1.01e-3, 0.0, 0.0)));
    }

    #[test]
    fn oblique_incidence_stretches_the_footprint_by_one_over_cosine() {
        let theta = 1.2f32;
        let d = Vec3::new(theta.sin(), -theta.cos(), 0.0);
        // Direction derivatives perpendicular to d, in the plane of incidence and across it.
        let across = Vec3::Z * 1e-3;
        let along = Vec3::new(theta.cos(), theta.sin(), 0.0) * 1e-3;
        let diff = RayDifferential {
            dp: [Vec3::ZERO; 2],
            dd: [along, across],
        };
        let t = 3.0;
        let hit = diff.at_hit(d, t, Vec3::Y).unwrap();
        let f = Footprint::new(Vec3::ZERO, &hit).unwrap();
        let expect = (t * 1e-3) * (t * 1e-3) / theta.cos();
        assert!(
            (f.area / expect - 1.0).abs() < 1e-4,
            "{} vs {expect}",
            f.area
        );
    }

    #[test]
    fn grazing_and_degenerate_footprints_are_refused_not_infinite() {
        let diff = RayDifferential {
            dp: [Vec3::ZERO; 2],
            dd: [Vec3::Y * 1e-3, Vec3::Z * 1e-3],
        };
        // Parallel to the plane: no hit point differential.
        assert!(diff.at_hit(Vec3::X, 1.0, Vec3::Y).is_none());
        let flat = RayDifferential {
            dp: [Vec3::X, Vec3::X * 2.0],
            dd: [Vec3::ZERO; 2],
        };
        assert!(Footprint::new(Vec3::ZERO, &flat).is_none());
    }
}
