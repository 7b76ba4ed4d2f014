//! A brandy snifter and the cognac in it, as closed surfaces of revolution (profiles for
//! [`crate::revolve`]).
//!
//! The glass is one closed solid: foot, stem and a spherical bowl with a wall of constant
//! thickness, the outer and inner surfaces joined by a round rim, and fillets where the stem
//! meets foot and bowl, so its profile has no crease (smooth normals everywhere but on the
//! axis). The cognac is a closed solid too: a spherical cap whose curved surface runs in the
//! middle of the glass wall, under a flat top. Where the two overlap (the inner half of the
//! wall) the glass, of higher priority, is the medium, so a path crosses glass -> cognac at the
//! glass's inner surface with no air between them (Schmidt and Budge's interface priorities).

use std::f64::consts::{FRAC_PI_2, PI};

use glam::DVec2;

use crate::revolve::Profile;

/// The snifter's dimensions, metres; the foot's bottom is at y = 0 on the axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snifter {
    pub foot_radius: f64,
    pub foot_thickness: f64,
    pub stem_radius: f64,
    /// Radius of the concave fillet between foot and stem.
    pub foot_fillet: f64,
    /// Radius of the concave fillet between stem and bowl.
    pub bowl_fillet: f64,
    /// Height of the bowl's centre.
    pub bowl_center: f64,
    pub bowl_radius: f64,
    pub wall: f64,
    /// Radius of the rim's outer edge (the opening).
    pub rim_radius: f64,
    /// Fraction of the bowl's volume (below the rim) the cognac fills.
    pub fill: f64,
}

/// A real snifter's size: 9 cm bowl with 3 mm walls, 6.2 cm opening, 12.8 cm tall.
pub const SNIFTER: Snifter = Snifter {
    foot_radius: 0.038,
    foot_thickness: 0.004,
    stem_radius: 0.0045,
    foot_fillet: 0.004,
    bowl_fillet: 0.006,
    bowl_center: 0.095,
    bowl_radius: 0.045,
    wall: 0.003,
    rim_radius: 0.031,
    fill: 1.0 / 3.0,
};

impl Snifter {
    fn center(&self) -> DVec2 {
        DVec2::new(0.0, self.bowl_center)
    }

    fn inner_radius(&self) -> f64 {
        self.bowl_radius - self.wall
    }

    /// Angle (from +r towards +y, about the bowl's centre) of the rim's outer edge.
    fn rim_angle(&self) -> f64 {
        (self.rim_radius / self.bowl_radius).acos()
    }

    /// The glass's closed profile, from the axis under the foot round to the axis at the bottom
    /// of the bowl's inside; `detail` scales the number of samples.
    pub fn glass(&self, detail: u32) -> Profile {
        let d = detail.max(1);
        let (rf, tf, rs) = (self.foot_radius, self.foot_thickness, self.stem_radius);
        let (f1, f2) = (self.foot_fillet, self.bowl_fillet);
        let (c, ro, ri) = (self.center(), self.bowl_radius, self.inner_radius());
        // The stem-bowl fillet: a circle of radius f2 touching the stem (r = rs) and, from
        // outside, the bowl's outer sphere.
        let fc = DVec2::new(
            rs + f2,
            c.y - ((ro + f2).powi(2) - (rs + f2).powi(2)).sqrt(),
        );
        let to_bowl = (c - fc).normalize();
        let touch = (fc - c).normalize();
        let rim = self.rim_angle();
        let rim_center = c + (ro - 0.5 * self.wall) * DVec2::new(rim.cos(), rim.sin());
        let mut p = Profile::default();
        p.line(
            DVec2::ZERO,
            DVec2::new(rf - 0.5 * tf, 0.0),
            -DVec2::Y,
            4 * d,
        )
        .arc(
            DVec2::new(rf - 0.5 * tf, 0.5 * tf),
            0.5 * tf,
            -FRAC_PI_2,
            FRAC_PI_2,
            true,
            8 * d,
        )
        .line(
            DVec2::new(rf - 0.5 * tf, tf),
            DVec2::new(rs + f1, tf),
            DVec2::Y,
            4 * d,
        )
        .arc(DVec2::new(rs + f1, tf + f1), f1, 1.5 * PI, PI, false, 6 * d)
        .line(
            DVec2::new(rs, tf + f1),
            DVec2::new(rs, fc.y),
            DVec2::X,
            8 * d,
        )
        .arc(fc, f2, PI, to_bowl.y.atan2(to_bowl.x), false, 6 * d)
        .arc(c, ro, touch.y.atan2(touch.x), rim, true, 48 * d)
        .arc(rim_center, 0.5 * self.wall, rim, rim + PI, true, 10 * d)
        .arc(c, ri, rim, -FRAC_PI_2, false, 56 * d);
        p
    }

    /// Height of the cognac's surface above the foot's bottom: the level that fills `fill` of
    /// the inside of the bowl below the rim (found by bisection on the spherical cap's volume).
    pub fn level(&self) -> f64 {
        let ri = self.inner_radius();
        let rim = self.rim_angle();
        let cap = |h: f64| PI * h * h * (3.0 * ri - h) / 3.0;
        let full = cap(ri * (1.0 + rim.sin()));
        let (mut lo, mut hi) = (0.0, ri * (1.0 + rim.sin()));
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if cap(mid) < self.fill * full {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.bowl_center - ri + 0.5 * (lo + hi)
    }

    /// The cognac's closed profile: from the axis at the bottom up the middle of the glass wall
    /// to the level, then the flat top back to the axis.
    pub fn cognac(&self, detail: u32) -> Profile {
        let d = detail.max(1);
        let c = self.center();
        let rm = self.bowl_radius - 0.5 * self.wall;
        let level = self.level();
        let top = ((level - c.y) / rm).asin();
        let edge = c + rm * DVec2::new(top.cos(), top.sin());
        let mut p = Profile::default();
        p.arc(c, rm, -FRAC_PI_2, top, true, 40 * d).line(
            DVec2::new(edge.x, level),
            DVec2::new(0.0, level),
            DVec2::Y,
            12 * d,
        );
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_glass_is_smooth_and_the_cognac_lies_in_the_middle_of_its_wall() {
        let s = SNIFTER;
        let g = s.glass(1);
        // Starts and ends on the axis; no crease (no point twice).
        assert_eq!(g.samples[0].p, DVec2::ZERO);
        assert_eq!(g.end().x, 0.0);
        assert!((g.end().y - (s.bowl_center - s.bowl_radius + s.wall)).abs() < 1e-12);
        for w in g.samples.windows(2) {
            assert!(w[0].p != w[1].p, "a crease at {:?}", w[0].p);
            // Neighbouring normals turn by less than 25 degrees: smooth enough to shade.
            assert!(w[0].n.dot(w[1].n) > 25f64.to_radians().cos(), "{w:?}");
        }
        for x in &g.samples {
            assert!((x.n.length() - 1.0).abs() < 1e-12);
        }
        // About a third of the bowl's volume: the level lies below the bowl's equator.
        let level = s.level();
        assert!(level > s.bowl_center - 0.5 * s.bowl_radius && level < s.bowl_center);
        let k = s.cognac(1);
        assert_eq!(k.samples[0].p.x, 0.0);
        assert_eq!(k.end(), DVec2::new(0.0, level));
        let c = DVec2::new(0.0, s.bowl_center);
        for x in &k.samples {
            let r = (x.p - c).length();
            // Inside the glass's outer surface; the curved part is between the walls.
            assert!(r < s.bowl_radius - 0.001);
            if x.n.y < 1.0 - 1e-9 {
                assert!((r - (s.bowl_radius - 0.5 * s.wall)).abs() < 1e-12);
            }
        }
    }
}
