//! The caustic radiance estimate (docs/algorithm.md, "The radiance estimate"):
//!
//! ```text
//! L_r(x, w_r) ~= 1/(pi r^2) * sum_p f_r(x, w_r, w_p) * dPhi_p
//! ```
//!
//! over the photons found near `x`, with the receiver's BRDF evaluated for each photon's own
//! incoming direction `w_p` (the paper's contribution: a glossy receiver's caustic changes shape
//! with its roughness). `r` is the distance to the N-th photon when N were found, and the maximum
//! radius R when fewer were (the search was then a fixed-radius one: dividing by the farthest
//! photon's distance would bias the estimate upwards). Photons arriving from behind the surface
//! (`w_p . n <= 0`) do not count. The cone filter of the paper's extended version is an option.

use glam::Vec3;

/// What the estimate needs to know of a photon; implemented by `photon_map::Photon` and, in
/// tests, by hand-made photons.
pub trait PhotonSample {
    fn position(&self) -> Vec3;
    /// Stored power, before the map's `power_scale` is applied.
    fn power(&self) -> Vec3;
    /// Unit vector pointing away from the surface, towards where the photon came from.
    fn incoming(&self) -> Vec3;
}

impl PhotonSample for photon_map::Photon {
    fn position(&self) -> Vec3 {
        photon_map::Photon::position(self)
    }
    fn power(&self) -> Vec3 {
        photon_map::Photon::power(self)
    }
    fn incoming(&self) -> Vec3 {
        photon_map::Photon::incoming(self)
    }
}

/// How photons are weighted inside the search disc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// Every photon weighs 1: the paper's estimate (the default).
    None,
    /// Cone filter, weight `1 - d/(k r)` with `k >= 1`, normalised by `(1 - 2/(3k)) pi r^2`.
    Cone { k: f32 },
}

/// Which region of the receiver an estimate averages over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// The paper's: the disc of the N nearest photons (at most R), per eye sample.
    Knn,
    /// The pixel's footprint (ray differentials), once per pixel per eye path: the pixel's
    /// box-filtered radiance. Where the footprint is unusable (degenerate, or wider than R),
    /// the paper's disc.
    Footprint,
    /// The larger of the footprint and the disc holding `min_photons` photons, that disc no
    /// wider than `max_blur` footprints or the disc holding `min_photons` at the map's mean
    /// density (whichever is larger): the footprint wherever it holds enough photons, so it
    /// converges to the footprint estimate as photons accumulate (the default).
    Auto,
}

/// The parameters of the estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateSettings {
    pub kernel: Kernel,
    /// N: the number of photons the paper's estimate wants.
    pub nearest: usize,
    /// R: the largest search radius.
    pub max_radius: f32,
    /// The photon weighting of the paper's disc.
    pub filter: Filter,
    /// N_min of the `Auto` kernel: below this many photons in the footprint, the disc holding
    /// N_min photons is used if it is larger.
    pub min_photons: usize,
    /// The `Auto` kernel's disc is at most this many footprint radii (the radius of the disc
    /// of the footprint's area) wide, unless the map is so sparse that the disc of
    /// `min_photons` at its mean density is wider: in a dense map the blur is bounded in pixels
    /// and light does not reach across walls thicker than that.
    pub max_blur: f32,
}

impl EstimateSettings {
    /// The paper's estimate: the N nearest photons within R, every photon weighing one.
    pub fn knn(nearest: usize, max_radius: f32) -> EstimateSettings {
        EstimateSettings {
            kernel: Kernel::Knn,
            nearest,
            max_radius,
            filter: Filter::None,
            min_photons: 32,
            max_blur: 4.0,
        }
    }

    /// Photons a query of the disc can ask for.
    pub fn disc_photons(&self) -> usize {
        match self.kernel {
            Kernel::Auto => self.min_photons,
            Kernel::Knn | Kernel::Footprint => self.nearest,
        }
        .max(1)
    }
}

/// The result of one estimate, with what the statistics report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Reflected radiance towards the viewer, W/(m^2 sr).
    pub radiance: Vec3,
    /// The radius `r` the estimate divided by.
    pub radius: f32,
    /// Photons found by the search (including those from behind the surface).
    pub found: usize,
}

/// `sum * power_scale / area` (a zero or non-positive area gives zero), in f64: a radiance
/// that f32 holds must not overflow on the way (1 / (pi r^2) alone is beyond f32 for r below
/// about 3e-20 m), and one beyond f32 is clamped to its largest value, never Inf.
pub fn over_area(sum: Vec3, power_scale: f32, area: f32) -> Vec3 {
    if area.is_nan() || area <= 0.0 {
        return Vec3::ZERO;
    }
    let v = sum.as_dvec3() * (power_scale as f64 / area as f64);
    v.min(glam::DVec3::splat(f32::MAX as f64)).as_vec3()
}

/// The caustic radiance estimate at a receiver point with unit normal `n` (facing the viewer),
/// over the photons `found` by an N-nearest search within `settings.max_radius`, with `dist2`
/// their squared distances to the point (same order, as the search reports them).
/// `power_scale` turns a stored power into watts (`PhotonMap::power_scale`, 1 / photons
/// emitted); `brdf(w_p)` is the receiver's f_r for the viewer's direction and the photon's
/// incoming direction `w_p`.
pub fn radiance_estimate<P: PhotonSample>(
    n: Vec3,
    found: &[P],
    dist2: &[f32],
    settings: &EstimateSettings,
    power_scale: f32,
    mut brdf: impl FnMut(Vec3) -> Vec3,
) -> Estimate {
    debug_assert_eq!(found.len(), dist2.len());
    let max_r2 = settings.max_radius * settings.max_radius;
    let mut r2 = if found.len() >= settings.nearest {
        dist2.iter().copied().fold(0.0f32, f32::max)
    } else {
        max_r2
    };
    // N photons piled on the point itself give r = 0, an infinite density: fall back to the
    // fixed-radius estimate rather than produce Inf.
    if r2 <= 0.0 {
        r2 = max_r2;
    }
    let result = |sum: Vec3, norm: f32| Estimate {
        radiance: over_area(sum, power_scale, norm),
        radius: r2.max(0.0).sqrt(),
        found: found.len(),
    };
    if found.is_empty() || r2 <= 0.0 {
        return result(Vec3::ZERO, 0.0);
    }
    let mut sum = Vec3::ZERO;
    match settings.filter {
        Filter::None => {
            for p in found {
                let wp = p.incoming();
                if wp.dot(n) > 0.0 {
                    sum += brdf(wp) * p.power();
                }
            }
            result(sum, std::f32::consts::PI * r2)
        }
        Filter::Cone { k } => {
            let k = k.max(1.0);
            let inv_kr = 1.0 / (k * r2.sqrt());
            for (p, &d2) in found.iter().zip(dist2) {
                let wp = p.incoming();
                if wp.dot(n) > 0.0 {
                    let w = (1.0 - d2.sqrt() * inv_kr).max(0.0);
                    sum += brdf(wp) * p.power() * w;
                }
            }
            result(sum, (1.0 - 2.0 / (3.0 * k)) * std::f32::consts::PI * r2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Copy)]
    struct P {
        pos: Vec3,
        power: Vec3,
        dir: Vec3,
    }
    impl PhotonSample for P {
        fn position(&self) -> Vec3 {
            self.pos
        }
        fn power(&self) -> Vec3 {
            self.power
        }
        fn incoming(&self) -> Vec3 {
            self.dir
        }
    }

    /// Squared distances to the origin, where the tests put the receiver point.
    fn d2(ps: &[P]) -> Vec<f32> {
        ps.iter().map(|p| p.pos.length_squared()).collect()
    }

    fn settings(n: usize, r: f32, filter: Filter) -> EstimateSettings {
        EstimateSettings {
            filter,
            ..EstimateSettings::knn(n, r)
        }
    }

    /// A deterministic low-discrepancy spread of `n` points in the unit disc (radius `rad`).
    fn disc(n: usize, rad: f32, power: Vec3, dir: Vec3) -> Vec<P> {
        (0..n)
            .map(|i| {
                let r = rad * ((i as f32 + 0.5) / n as f32).sqrt();
                let a = i as f32 * 2.399_963; // golden angle
                P {
                    pos: Vec3::new(r * a.cos(), 0.0, r * a.sin()),
                    power,
                    dir,
                }
            })
            .collect()
    }

    #[test]
    fn n_found_divides_by_the_farthest_photon() {
        let ps = vec![
            P {
                pos: Vec3::new(0.1, 0.0, 0.0),
                power: Vec3::ONE,
                dir: Vec3::Y,
            },
            P {
                pos: Vec3::new(0.0, 0.0, -0.2),
                power: Vec3::new(2.0, 0.0, 1.0),
                dir: Vec3::Y,
            },
        ];
        let e = radiance_estimate(
            Vec3::Y,
            &ps,
            &d2(&ps),
            &settings(2, 1.0, Filter::None),
            0.5,
            |_| Vec3::splat(1.0 / std::f32::consts::PI),
        );
        let expect =
            Vec3::new(3.0, 1.0, 2.0) * 0.5 / std::f32::consts::PI / (std::f32::consts::PI * 0.04);
        assert!((e.radiance - expect).abs().max_element() < 1e-5 * expect.max_element());
        assert!((e.radius - 0.2).abs() < 1e-6);
        assert_eq!(e.found, 2);
    }

    #[test]
    fn fewer_than_n_found_divides_by_the_max_radius() {
        let ps = vec![P {
            pos: Vec3::new(0.01, 0.0, 0.0),
            power: Vec3::ONE,
            dir: Vec3::Y,
        }];
        let e = radiance_estimate(
            Vec3::Y,
            &ps,
            &d2(&ps),
            &settings(10, 0.5, Filter::None),
            1.0,
            |_| Vec3::ONE,
        );
        let expect = 1.0 / (std::f32::consts::PI * 0.25);
        assert!((e.radiance.x - expect).abs() < 1e-5 * expect);
        assert_eq!(e.radius, 0.5);
    }

    #[test]
    fn photons_from_behind_the_surface_do_not_count() {
        let mut ps = disc(50, 0.1, Vec3::ONE, Vec3::Y);
        let front = radiance_estimate(
            Vec3::Y,
            &ps,
            &d2(&ps),
            &settings(50, 1.0, Filter::None),
            1.0,
            |_| Vec3::ONE,
        );
        // Same positions, plus as many arriving from below (and one grazing exactly): the
        // radius is unchanged, the sum too.
        let behind: Vec<P> = ps
            .iter()
            .map(|p| P {
                dir: Vec3::new(0.0, -1.0, 0.0),
                ..*p
            })
            .collect();
        ps.extend(behind);
        ps.push(P {
            pos: Vec3::ZERO,
            power: Vec3::splat(100.0),
            dir: Vec3::X,
        });
        let both = radiance_estimate(
            Vec3::Y,
            &ps,
            &d2(&ps),
            &settings(101, 1.0, Filter::None),
            1.0,
            |_| Vec3::ONE,
        );
        assert!((both.radiance - front.radiance).abs().max_element() < 1e-4);
        assert!((both.radius - front.radius).abs() < 1e-6);
    }

    #[test]
    fn the_brdf_sees_each_photons_own_direction() {
        let a = Vec3::new(0.6, 0.8, 0.0);
        let b = Vec3::new(-0.6, 0.8, 0.0);
        let ps = vec![
            P {
                pos: Vec3::new(0.1, 0.0, 0.0),
                power: Vec3::ONE,
                dir: a,
            },
            P {
                pos: Vec3::new(-0.1, 0.0, 0.0),
                power: Vec3::ONE,
                dir: b,
            },
        ];
        // A BRDF that is 3 for direction a and 1 for anything else.
        let e = radiance_estimate(
            Vec3::Y,
            &ps,
            &d2(&ps),
            &settings(2, 1.0, Filter::None),
            1.0,
            |w| {
                if w.distance(a) < 1e-6 {
                    Vec3::splat(3.0)
                } else {
                    Vec3::ONE
                }
            },
        );
        let expect = 4.0 / (std::f32::consts::PI * 0.01);
        assert!((e.radiance.x - expect).abs() < 1e-4 * expect);
    }

    #[test]
    fn uniform_density_is_recovered_by_both_filters() {
        // 20000 photons of power 1 spread evenly over a unit disc: irradiance 20000/pi.
        let ps = disc(20_000, 1.0, Vec3::ONE, Vec3::Y);
        let e_true = 20_000.0 / std::f32::consts::PI;
        // The nearest 400 to the centre: take them by brute force.
        let mut near: Vec<P> = ps.clone();
        near.sort_by(|p, q| p.pos.length().total_cmp(&q.pos.length()));
        near.truncate(400);
        let plain = radiance_estimate(
            Vec3::Y,
            &near,
            &d2(&near),
            &settings(400, 1.0, Filter::None),
            1.0,
            |_| Vec3::ONE,
        );
        assert!(
            (plain.radiance.x / e_true - 1.0).abs() < 0.01,
            "{}",
            plain.radiance.x / e_true
        );
        for k in [1.0, 1.5, 3.0] {
            let cone = radiance_estimate(
                Vec3::Y,
                &near,
                &d2(&near),
                &settings(400, 1.0, Filter::Cone { k }),
                1.0,
                |_| Vec3::ONE,
            );
            assert!(
                (cone.radiance.x / e_true - 1.0).abs() < 0.02,
                "k {k}: {}",
                cone.radiance.x / e_true
            );
        }
    }

    #[test]
    fn photons_piled_on_the_point_stay_finite() {
        let ps = vec![
            P {
                pos: Vec3::ZERO,
                power: Vec3::ONE,
                dir: Vec3::Y,
            };
            5
        ];
        let e = radiance_estimate(
            Vec3::Y,
            &ps,
            &d2(&ps),
            &settings(5, 0.1, Filter::None),
            1.0,
            |_| Vec3::ONE,
        );
        assert!(e.radiance.is_finite());
        let expect = 5.0 / (std::f32::consts::PI * 0.01);
        assert!((e.radiance.x - expect).abs() < 1e-4 * expect);
        let none: [P; 0] = [];
        let e = radiance_estimate(
            Vec3::Y,
            &none,
            &d2(&none),
            &settings(5, 0.1, Filter::None),
            1.0,
            |_| Vec3::ONE,
        );
        assert_eq!(e.radiance, Vec3::ZERO);
    }
}
