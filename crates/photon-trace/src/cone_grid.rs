//! An index over a light's cones: a grid on the sphere of directions (rows uniform in z,
//! columns uniform in the angle around z) listing, for each cell, the cones that may hold a
//! direction in it. Counting the cones that hold a direction (the emission density's `n(w)`)
//! then tests the few cones listed in its cell instead of all of them, so the cost of emitting
//! a photon, and of building the projection map, no longer grows with the number of specular
//! objects. The lists are conservative (a cone's extent is widened a little for rounding), and
//! the cones are still tested exactly, so the count is the same as over all the cones.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

use crate::cone::Cone;

/// Below this many cones, testing them all is cheaper than a lookup.
pub const MIN_CONES: usize = 8;

/// The cones of one light, indexed by cells of the sphere of directions.
#[derive(Clone, Debug)]
pub struct ConeGrid {
    rows: usize,
    cols: usize,
    /// Cell `c` lists `entries[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    entries: Vec<u32>,
    /// Cones covering more than a few cells: listed once, tested for every direction.
    wide: Vec<u32>,
}

/// The angular margin (radians) added to every cone's extent: far above the rounding of the
/// cell lookup and of the cone test, far below a cell.
const MARGIN: f64 = 1e-9;

impl ConeGrid {
    /// The index of `cones` (their order is the caller's cone numbering).
    pub fn new(cones: &[Cone]) -> ConeGrid {
        // About one cell per cone (cones are usually narrow and spread out), within bounds.
        let rows = ((2.0 * (cones.len() as f64).sqrt()) as usize)
            .next_power_of_two()
            .clamp(16, 512);
        let cols = 2 * rows;
        let cells = rows * cols;
        let mut per_cell: Vec<Vec<u32>> = vec![Vec::new(); cells];
        let mut wide = Vec::new();
        for (i, cone) in cones.iter().enumerate() {
            match Self::extent(rows, cols, cone) {
                Some((r0, r1, c0, ncols)) if (r1 - r0 + 1) * ncols <= cells / 16 => {
                    for r in r0..=r1 {
                        for c in 0..ncols {
                            per_cell[r * cols + (c0 + c) % cols].push(i as u32);
                        }
                    }
                }
                _ => wide.push(i as u32),
            }
        }
        let mut start = Vec::with_capacity(cells + 1);
        let mut entries = Vec::new();
        start.push(0);
        for list in per_cell {
            entries.extend(list);
            start.push(entries.len() as u32);
        }
        ConeGrid {
            rows,
            cols,
            start,
            entries,
            wide,
        }
    }

    fn row_of(rows: usize, z: f64) -> usize {
        (((1.0 - z) * 0.5 * rows as f64).floor().max(0.0) as usize).min(rows - 1)
    }

    fn col_of(cols: usize, phi: f64) -> usize {
        ((phi.rem_euclid(TAU) / TAU * cols as f64).floor().max(0.0) as usize).min(cols - 1)
    }

    /// The cells a cone may touch: rows `r0..=r1` and `ncols` columns from `c0` (wrapping);
    /// None when it spans every column.
    fn extent(rows: usize, cols: usize, cone: &Cone) -> Option<(usize, usize, usize, usize)> {
        let a = cone.axis();
        let theta_a = a.z.clamp(-1.0, 1.0).acos();
        // The half-angle from 1 - cos (accurate for narrow cones), widened by the margin and
        // by the rounding of the cone test itself (about 1e-16 in cosine).
        let one_minus_cos = 1.0 - cone.cos_max();
        let theta_c = 2.0 * (one_minus_cos / 2.0).clamp(0.0, 1.0).sqrt().asin();
        let theta_c = theta_c + MARGIN + 1e-15 / theta_c.sin().max(1e-300);
        let (lo, hi) = (theta_a - theta_c, theta_a + theta_c);
        if lo <= 0.0 || hi >= PI {
            return None;
        }
        let r0 = Self::row_of(rows, lo.cos() + MARGIN);
        let r1 = Self::row_of(rows, hi.cos() - MARGIN);
        // The largest angle around z of a cap not holding a pole: asin(sin theta_c / sin theta_a).
        let ratio = theta_c.sin() / theta_a.sin();
        if ratio >= 1.0 {
            return None;
        }
        let half = ratio.asin() + MARGIN;
        let phi_a = a.y.atan2(a.x);
        let first = ((phi_a - half) / TAU * cols as f64).floor();
        let last = ((phi_a + half) / TAU * cols as f64).floor();
        let ncols = (last - first) as usize + 1;
        if ncols >= cols {
            return None;
        }
        let c0 = (first as i64).rem_euclid(cols as i64) as usize;
        Some((r0, r1, c0, ncols))
    }

    /// The cones that may hold the unit direction `w` (each at most once): every cone that
    /// holds it is among them.
    pub fn candidates(&self, w: DVec3) -> impl Iterator<Item = usize> + '_ {
        let r = Self::row_of(self.rows, w.z);
        let c = Self::col_of(self.cols, w.y.atan2(w.x));
        let cell = r * self.cols + c;
        let listed = &self.entries[self.start[cell] as usize..self.start[cell + 1] as usize];
        self.wide.iter().chain(listed).map(|&i| i as usize)
    }

    /// Entries listed over all cells (for statistics and tests).
    pub fn listed(&self) -> usize {
        self.entries.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::PhotonRng;
    use glam::Vec3;

    fn random_unit(r: &mut PhotonRng) -> Vec3 {
        let z = 1.0 - 2.0 * r.next_f64();
        let phi = TAU * r.next_f64();
        let s = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, z as f32).normalize()
    }

    /// Every cone holding a direction is a candidate for it: random cones of all sizes
    /// (pinholes to hemispheres, some at the poles and on the seam of the angle around z),
    /// probed at random directions and at directions on and next to their rims.
    #[test]
    fn candidates_hold_every_cone_that_holds_the_direction() {
        let mut r = PhotonRng::new(77, 0);
        let mut cones = Vec::new();
        for i in 0..3000 {
            let axis = match i % 50 {
                0 => Vec3::Z,
                1 => Vec3::NEG_Z,
                2 => Vec3::new(1.0, -1e-7, 0.3).normalize(),
                _ => random_unit(&mut r),
            };
            let half: f64 = match i % 4 {
                0 => 1e-6,
                1 => 1e-3,
                2 => 0.03,
                _ => 0.5 * r.next_f64(),
            };
            // A sphere of radius sin(half) at distance 1 subtends exactly `half`.
            cones.push(Cone::bounding(Vec3::ZERO, axis, half.sin() as f32));
        }
        let grid = ConeGrid::new(&cones);
        assert!(grid.listed() > 0 && !grid.wide.is_empty());
        let check = |w: Vec3| {
            let wd = w.as_dvec3();
            let candidates: Vec<usize> = grid.candidates(wd).collect();
            for (i, c) in cones.iter().enumerate() {
                if c.contains(wd) {
                    assert!(
                        candidates.contains(&i),
                        "cone {i} holds {w} but is not listed"
                    );
                }
            }
        };
        for _ in 0..20_000 {
            check(random_unit(&mut r));
        }
        // On and next to the rims: directions at the cone's half-angle from its axis.
        for c in cones.iter().step_by(7) {
            let a = c.axis();
            let (t, b) = a.any_orthonormal_pair();
            let theta = c.cos_max().clamp(-1.0, 1.0).acos();
            for j in 0..16 {
                let phi = TAU * (j as f64 + 0.5 * r.next_f64()) / 16.0;
                for d in [-1e-12, 0.0, 1e-12] {
                    let th = theta + d;
                    let w = a * th.cos() + (t * phi.cos() + b * phi.sin()) * th.sin();
                    check(w.as_vec3().normalize());
                }
            }
        }
    }

    #[test]
    fn narrow_spread_cones_are_listed_in_few_cells() {
        // 10,000 cones of half a degree spread over a hemisphere: a few cells each, none
        // listed as wide except one around the pole.
        let mut r = PhotonRng::new(5, 0);
        let cones: Vec<Cone> = (0..10_000)
            .map(|_| {
                let mut w = random_unit(&mut r);
                w.z = w.z.abs();
                Cone::around(w.normalize(), 0.5f32.to_radians().cos())
            })
            .collect();
        let grid = ConeGrid::new(&cones);
        // Only a cone around the pole spans every column.
        for &i in &grid.wide {
            let a = cones[i as usize].axis();
            assert!(a.z.abs().acos() < 0.51f64.to_radians(), "wide cone at {a}");
        }
        let per_cone = grid.listed() as f64 / cones.len() as f64;
        assert!(per_cone < 16.0, "{per_cone} cells a cone");
    }
}
