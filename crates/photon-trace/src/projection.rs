//! The projection map (Jensen): for one light, a grid over the sphere of directions marking
//! the cells through which the light sees a specular surface first. Cells are equal-area
//! (rows uniform in cos(theta), columns uniform in phi), so a marked cell is chosen uniformly
//! and a direction drawn uniformly inside it.
//!
//! The map is built by casting a few rays per cell and then grown by one cell in every
//! direction, so it may still miss a thin object. It is therefore used only as one part of a
//! mixture with the conservative bounding cones ([`crate::aim::Aim`]): the density of the
//! mixture is positive wherever a cone is, so the estimate stays unbiased, and the map puts most
//! photons where they make caustics.

use glam::Vec3;
use rayon::prelude::*;

/// A projection map of `rows` x `cols` equal-area cells.
#[derive(Clone, Debug)]
pub struct ProjectionMap {
    rows: u32,
    cols: u32,
    /// One bit per cell.
    mask: Vec<u64>,
    /// The marked cells, in index order (for uniform choice).
    marked: Vec<u32>,
    /// Where each row's marked cells start in `marked` (rows + 1 offsets).
    row_start: Vec<u32>,
    /// The row of each marked cell (`marked[i] / cols`, kept so that sampling divides nothing).
    marked_row: Vec<u32>,
    /// The density of [`ProjectionMap::sample`] inside a marked cell, `1 / solid_angle`.
    marked_density: f64,
    /// The cosine and sine of each column's first angle, `2 pi c / cols`.
    columns: Vec<(f64, f64)>,
    /// A column's width in angle, `2 pi / cols`.
    column_width: f64,
    /// Per row: where its marked cells start in `marked`, their number and its inverse (0 for
    /// none), as [`ProjectionMap::sample_at`] uses them.
    row_shares: Vec<[f64; 3]>,
    /// A row's height in z, `2 / rows`.
    row_height: f64,
}

/// Rays cast per cell while building (a fixed 2 x 2 stratified pattern: no randomness, so every
/// shard builds the same map).
const STRATA: u32 = 2;

/// Cells a task of the build probes.
const PROBE_TASK: usize = 512;

impl ProjectionMap {
    /// Marks the cells where `sees_specular(direction)` holds for one of the probe directions,
    /// grown by one cell. None when nothing is marked.
    pub fn build(
        rows: u32,
        cols: u32,
        sees_specular: impl Fn(Vec3) -> bool + Sync,
    ) -> Option<ProjectionMap> {
        ProjectionMap::build_within(rows, cols, None, sees_specular)
    }

    /// [`ProjectionMap::build`] for a `sees_specular` that holds only inside the cone `within`
    /// (unit axis, cosine of the half-angle): rows of cells that lie wholly outside it are not
    /// probed (the same map).
    pub fn build_within(
        rows: u32,
        cols: u32,
        within: Option<(Vec3, f64)>,
        sees_specular: impl Fn(Vec3) -> bool + Sync,
    ) -> Option<ProjectionMap> {
        let cells = rows * cols;
        let probes = Probes::new(rows, cols);
        let probed: Vec<bool> = (0..rows)
            .map(|r| within.is_none_or(|(axis, cos)| band_may_meet(rows, r, axis, cos)))
            .collect();
        // Tasks of a row or so: whole rows outside the band cost nothing, and a larger piece
        // run to its end on one thread while the other waits.
        let hit: Vec<bool> = (0..cells)
            .into_par_iter()
            .with_min_len(PROBE_TASK)
            .with_max_len(PROBE_TASK)
            .map(|c| {
                probed[(c / cols) as usize]
                    && (0..STRATA * STRATA).any(|s| sees_specular(probes.direction(c, s)))
            })
            .collect();
        let mut mask = vec![0u64; (cells as usize).div_ceil(64)];
        let mut mark = |r: i64, c: i64| {
            let i = (r * cols as i64 + c) as usize;
            mask[i / 64] |= 1 << (i % 64);
        };
        for r in 0..rows as i64 {
            for c in 0..cols as i64 {
                if !hit[(r * cols as i64 + c) as usize] {
                    continue;
                }
                for rr in (r - 1).max(0)..=(r + 1).min(rows as i64 - 1) {
                    // Next to a pole, a cell's neighbours span every column.
                    if rr == 0 || rr == rows as i64 - 1 {
                        (0..cols as i64).for_each(|cc| mark(rr, cc));
                    } else {
                        (-1..=1).for_each(|dc| mark(rr, (c + dc).rem_euclid(cols as i64)));
                    }
                }
            }
        }
        let marked: Vec<u32> = (0..cells)
            .filter(|&i| mask[i as usize / 64] >> (i % 64) & 1 == 1)
            .collect();
        if marked.is_empty() {
            return None;
        }
        let row_start: Vec<u32> = (0..=rows)
            .map(|r| marked.partition_point(|&c| c < r * cols) as u32)
            .collect();
        let marked_row = marked.iter().map(|&c| c / cols).collect();
        let row_shares = row_start
            .windows(2)
            .map(|w: &[u32]| {
                let n = (w[1] - w[0]) as f64;
                [w[0] as f64, n, if n > 0.0 { 1.0 / n } else { 0.0 }]
            })
            .collect();
        let mut map = ProjectionMap {
            rows,
            cols,
            mask,
            marked,
            row_start,
            marked_row,
            marked_density: 0.0,
            columns: (0..cols)
                .map(|c| {
                    let (sin, cos) = (std::f64::consts::TAU * c as f64 / cols as f64).sin_cos();
                    (cos, sin)
                })
                .collect(),
            column_width: std::f64::consts::TAU / cols as f64,
            row_shares,
            row_height: 2.0 / rows as f64,
        };
        map.marked_density = 1.0 / map.solid_angle();
        Some(map)
    }

    pub fn cell_solid_angle(&self) -> f64 {
        4.0 * std::f64::consts::PI / (self.rows as f64 * self.cols as f64)
    }

    /// Solid angle of the marked cells.
    pub fn solid_angle(&self) -> f64 {
        self.marked.len() as f64 * self.cell_solid_angle()
    }

    /// The cell holding a unit direction.
    pub fn cell_of(&self, d: Vec3) -> u32 {
        let r = (((1.0 - d.z) * 0.5 * self.rows as f32) as u32).min(self.rows - 1);
        let phi = d.y.atan2(d.x).rem_euclid(std::f32::consts::TAU);
        let c = ((phi / std::f32::consts::TAU * self.cols as f32) as u32).min(self.cols - 1);
        r * self.cols + c
    }

    pub fn is_marked(&self, cell: u32) -> bool {
        self.mask[cell as usize / 64] >> (cell % 64) & 1 == 1
    }

    /// Density (per steradian) of [`ProjectionMap::sample`] in any marked cell.
    pub fn marked_density(&self) -> f64 {
        self.marked_density
    }

    /// Density (per steradian) of [`ProjectionMap::sample`] at a direction in `cell`.
    pub fn density(&self, cell: u32) -> f64 {
        if self.is_marked(cell) {
            self.marked_density
        } else {
            0.0
        }
    }

    /// A direction uniform over the marked cells, and its cell, from three uniform numbers.
    pub fn sample(&self, pick: f64, u: f32, v: f32) -> (Vec3, u32) {
        let k = ((pick * self.marked.len() as f64) as usize).min(self.marked.len() - 1);
        let cell = self.marked[k];
        (cell_direction(self.rows, self.cols, cell, u, v), cell)
    }

    /// Asks for what [`ProjectionMap::sample_at`]`(u, v)` reads, which is at random for
    /// low-discrepancy points (consecutive photons land far apart): with `cell` false the row
    /// lookup, with `cell` true, once that has arrived (a photon later), the cell. Each was a
    /// cache miss that took a third of a photon's emission time on `ring`.
    ///
    /// In fixed point, `u` and `v` as fractions of 2^32 and 2^64: a hint needs no float
    /// conversions, and one rounded the other way asks for a neighbouring entry.
    #[inline]
    pub fn prefetch(&self, u: u64, v: u64, cell: bool) {
        let scaled = |x: u64, n: usize, bits: u32| ((x as u128 * n as u128) >> bits) as usize;
        let t = scaled(v, self.marked.len(), 64);
        if !cell {
            if let Some(row) = self.marked_row.get(t) {
                photon_map::prefetch(row);
            }
            return;
        }
        let Some(&row) = self.marked_row.get(t) else {
            return;
        };
        let (a, b) = (
            self.row_start[row as usize],
            self.row_start[row as usize + 1],
        );
        if let Some(cell) = self
            .marked
            .get(a as usize + scaled(u, (b - a) as usize, 32))
        {
            photon_map::prefetch(cell);
        }
    }

    /// A direction uniform over the marked cells, and its cell, from a point of the unit
    /// square: `v` chooses the row by the rows' shares of the marked cells and the height
    /// inside it, `u` the cell among the row's marked cells and the angle inside it (the
    /// inverse of the marginal and conditional distributions). Measure-preserving, and
    /// continuous inside every run of marked cells and across rows that mark the same
    /// columns, so a well-stratified point set stays well stratified.
    pub fn sample_at(&self, u: f64, v: f64) -> (Vec3, u32) {
        let m = self.marked.len();
        let t = v * m as f64;
        let row = self.marked_row[(t as usize).min(m - 1)];
        let [a, n, per] = self.row_shares[row as usize];
        let height = ((t - a) * per).clamp(0.0, 1.0);
        let s = u * n;
        let j = (s as usize).min(n as usize - 1);
        let cell = self.marked[a as usize + j];
        let across = (s - j as f64).clamp(0.0, 1.0);
        let c = cell - row * self.cols;
        let z = 1.0 - (row as f64 + height) * self.row_height;
        let sin = (1.0 - z * z).max(0.0).sqrt();
        let (cp, sp) = self.angle(c, across);
        // A unit vector to f64 rounding: in f32 it is as close to unit as `normalize` would
        // make it, and a division and a square root shorter.
        (
            Vec3::new((sin * cp) as f32, (sin * sp) as f32, z as f32),
            cell,
        )
    }

    /// The cosine and sine of the angle `across` (in [0, 1]) of the way over column `c`: the
    /// column's first angle (tabulated) turned by the rest, `d` at most a column's width
    /// (2 pi / cols), whose sine and cosine are their Taylor series to d^7 / 7! and d^8 / 8!
    /// (the first term left out is below 1e-22 for photon-trace's 512 columns, 3e-15 for 64).
    /// libm's `sincosf` of the angle in f32, which this replaces, was about a seventh of the
    /// emission's time on `ring`.
    #[inline]
    fn angle(&self, c: u32, across: f64) -> (f64, f64) {
        // Horner's rule with the coefficients as constants: divisions would each cost more
        // than the rest.
        const S: [f64; 3] = [1.0 / 6.0, 1.0 / 120.0, 1.0 / 5040.0];
        const C: [f64; 4] = [1.0 / 2.0, 1.0 / 24.0, 1.0 / 720.0, 1.0 / 40320.0];
        let (c0, s0) = self.columns[c as usize];
        let d = across * self.column_width;
        let d2 = d * d;
        let sin_d = d * (1.0 - d2 * (S[0] - d2 * (S[1] - d2 * S[2])));
        let cos_d = 1.0 - d2 * (C[0] - d2 * (C[1] - d2 * (C[2] - d2 * C[3])));
        (c0 * cos_d - s0 * sin_d, s0 * cos_d + c0 * sin_d)
    }
}

/// The build's probe directions: [`cell_direction`] at the [`STRATA`] x [`STRATA`] points of
/// every cell, from [`row_height`] and [`column_angle`] tabulated per row and column (the same
/// numbers, computed once: their sines and cosines were a tenth of the build's instructions).
struct Probes {
    cols: u32,
    /// Per row and stratum of u: z and the sine of theta.
    z: Vec<(f32, f32)>,
    /// Per column and stratum of v: the sine and cosine of phi.
    phi: Vec<(f32, f32)>,
}

impl Probes {
    fn new(rows: u32, cols: u32) -> Probes {
        let at = |s: u32| (s as f32 + 0.5) / STRATA as f32;
        let z = (0..rows * STRATA)
            .map(|i| row_height(rows, i / STRATA, at(i % STRATA)))
            .collect();
        let phi = (0..cols * STRATA)
            .map(|i| column_angle(cols, i / STRATA, at(i % STRATA)).sin_cos())
            .collect();
        Probes { cols, z, phi }
    }

    /// [`cell_direction`] of cell `c` at probe `s` (u from `s % STRATA`, v from `s / STRATA`).
    fn direction(&self, c: u32, s: u32) -> Vec3 {
        let (r, col) = (c / self.cols, c % self.cols);
        let (z, sin) = self.z[(r * STRATA + s % STRATA) as usize];
        let (sp, cp) = self.phi[(col * STRATA + s / STRATA) as usize];
        Vec3::new(sin * cp, sin * sp, z).normalize()
    }
}

/// The direction at (u, v) in [0, 1)^2 inside cell `c`, uniform in solid angle.
fn cell_direction(rows: u32, cols: u32, c: u32, u: f32, v: f32) -> Vec3 {
    let (z, s) = row_height(rows, c / cols, u);
    let (sp, cp) = column_angle(cols, c % cols, v).sin_cos();
    Vec3::new(s * cp, s * sp, z).normalize()
}

/// z = cos(theta) at `u` in [0, 1) down row `r`, and sin(theta).
#[inline]
fn row_height(rows: u32, r: u32, u: f32) -> (f32, f32) {
    let z = 1.0 - 2.0 * (r as f32 + u) / rows as f32;
    (z, (1.0 - z * z).max(0.0).sqrt())
}

/// Whether a direction of row `r`'s band of z (widened past the probes' rounding) may lie in
/// the cone around the unit `axis` of half-angle cosine `cos`. Over the band, axis . d at the
/// best phi is cos(theta - theta_axis), largest where theta is nearest the axis's: 1 when the
/// axis's z is in the band, else at the nearer edge.
fn band_may_meet(rows: u32, r: u32, axis: Vec3, cos: f64) -> bool {
    const MARGIN: f64 = 1e-4;
    let a = axis.as_dvec3();
    let h = 2.0 / rows as f64;
    let (lo, hi) = (1.0 - (r + 1) as f64 * h - 1e-6, 1.0 - r as f64 * h + 1e-6);
    let (lo, hi) = (lo.max(-1.0), hi.min(1.0));
    if (lo..=hi).contains(&a.z) || cos.is_nan() || cos <= -1.0 {
        return true;
    }
    let rho = (a.x * a.x + a.y * a.y).sqrt();
    let at = |z: f64| rho * (1.0 - z * z).max(0.0).sqrt() + a.z * z;
    let z = if a.z > hi { hi } else { lo };
    at(z) >= cos - MARGIN
}

/// phi at `v` in [0, 1) across column `col`.
#[inline]
fn column_angle(cols: u32, col: u32, v: f32) -> f32 {
    std::f32::consts::TAU * (col as f32 + v) / cols as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::PhotonRng;

    #[test]
    fn column_angles_match_libm() {
        for cols in [64, 512, 1024] {
            let map = ProjectionMap::build(8, cols, |d| d.z.abs() < 0.5).unwrap();
            for c in 0..cols {
                for k in 0..=16 {
                    let across = k as f64 / 16.0;
                    let phi = std::f64::consts::TAU * (c as f64 + across) / cols as f64;
                    let (cp, sp) = map.angle(c, across);
                    assert!((cp - phi.cos()).abs() < 1e-14, "{cols} {c} {across}");
                    assert!((sp - phi.sin()).abs() < 1e-14, "{cols} {c} {across}");
                }
            }
        }
    }

    #[test]
    fn probes_are_cell_direction_to_the_bit() {
        for (rows, cols) in [(256, 512), (7, 13)] {
            let probes = Probes::new(rows, cols);
            for c in 0..rows * cols {
                for s in 0..STRATA * STRATA {
                    let u = ((s % STRATA) as f32 + 0.5) / STRATA as f32;
                    let v = ((s / STRATA) as f32 + 0.5) / STRATA as f32;
                    let want = cell_direction(rows, cols, c, u, v);
                    assert_eq!(
                        probes.direction(c, s).to_array(),
                        want.to_array(),
                        "{c} {s}"
                    );
                }
            }
        }
    }

    #[test]
    fn samples_fall_in_their_cell_and_cells_are_found_again() {
        let map = ProjectionMap::build(64, 128, |d| d.x > 0.5 && d.z.abs() < 0.3).unwrap();
        for k in 0..20_000 {
            let mut r = PhotonRng::new(1, k);
            let (d, cell) = map.sample(r.next_f64(), r.next_f32(), r.next_f32());
            assert!((d.length() - 1.0).abs() < 1e-5);
            assert!(map.is_marked(cell));
            // Away from cell borders the direction maps back to its cell.
            let found = map.cell_of(d);
            let (fr, fc) = (found / 128, found % 128);
            let (cr, cc) = (cell / 128, cell % 128);
            assert!(fr.abs_diff(cr) <= 1 && (fc.abs_diff(cc) <= 1 || fc.abs_diff(cc) == 127));
        }
    }

    /// `sample_at` is measure-preserving onto the marked cells: a well-spread point set of the
    /// square puts the same number of directions into every marked cell (R2 points, 400 a
    /// cell: within 5% of that in each, 2.7% measured; independent random points would miss
    /// by 5% in a typical cell and by 15% in the worst), and each direction lies in the cell
    /// it reports (but for rounding right on a border).
    #[test]
    fn sample_at_fills_every_marked_cell_evenly_and_stays_in_it() {
        let map = ProjectionMap::build(64, 128, |d| d.x > 0.3 && d.z.abs() < 0.4).unwrap();
        let m = map.marked.len();
        let per_cell = 400;
        let n = (m * per_cell) as u64;
        let mut counts = vec![0u32; (64 * 128) as usize];
        let mut elsewhere = 0;
        for k in 0..n {
            let [u, v] = crate::sequence::r2(7, 0, k);
            let (d, cell) = map.sample_at(u, v);
            assert!((d.length() - 1.0).abs() < 1e-5);
            assert!(map.is_marked(cell));
            counts[cell as usize] += 1;
            elsewhere += (map.cell_of(d) != cell) as u32;
        }
        assert!(
            elsewhere as f64 <= 1e-4 * n as f64,
            "{elsewhere} of {n} off their cell"
        );
        for &c in &map.marked {
            let got = counts[c as usize] as f64;
            assert!(
                (got / per_cell as f64 - 1.0).abs() < 0.05,
                "cell {c}: {got} directions, {per_cell} expected"
            );
        }
    }

    /// Sampling and the prefetch stay in bounds up to the square's edges.
    #[test]
    fn prefetch_stays_in_bounds_up_to_the_edges() {
        let map = ProjectionMap::build(16, 32, |d| d.x > 0.9).unwrap();
        let edge = 1.0 - f64::EPSILON;
        for u in [0.0, 0.25, 0.5, edge] {
            for v in [0.0, 0.3, 0.7, edge] {
                assert!(map.is_marked(map.sample_at(u, v).1));
            }
        }
        for u in [0, 1 << 31, u32::MAX as u64] {
            for v in [0, 1 << 63, u64::MAX] {
                map.prefetch(u, v, false);
                map.prefetch(u, v, true);
            }
        }
    }

    #[test]
    fn marks_cover_the_probed_region_grown_by_a_cell() {
        // A cap of directions: every direction in it lies in a marked cell, and the marked
        // solid angle is the cap's plus a rim of about one cell.
        let cap = |d: Vec3| d.dot(Vec3::new(0.6, 0.0, 0.8)) > 0.95;
        let map = ProjectionMap::build(128, 256, cap).unwrap();
        let mut inside = 0;
        for k in 0..100_000 {
            let mut r = PhotonRng::new(2, k);
            let z = 1.0 - 2.0 * r.next_f32();
            let phi = std::f32::consts::TAU * r.next_f32();
            let s = (1.0 - z * z).sqrt();
            let d = Vec3::new(s * phi.cos(), s * phi.sin(), z);
            if cap(d) {
                inside += 1;
                assert!(
                    map.is_marked(map.cell_of(d)),
                    "{d} in the cap but not marked"
                );
            }
        }
        assert!(inside > 1000);
        let cap_omega = 2.0 * std::f64::consts::PI * 0.05;
        assert!(map.solid_angle() > cap_omega && map.solid_angle() < 1.6 * cap_omega);
        assert!(ProjectionMap::build(16, 32, |_| false).is_none());
    }

    /// Rows outside the cone are left unprobed, and the map is the one probed everywhere: for
    /// caps of every size and tilt (one around a pole), a hemisphere and the whole sphere; a
    /// cone narrower than the probed region changes it.
    #[test]
    fn rows_outside_the_cone_change_nothing() {
        let mut rng = test_kit::Rng(5);
        for (axis, cos) in [
            (Vec3::new(0.6, 0.0, 0.8), 0.95),
            (Vec3::Z, 0.999),
            (Vec3::new(0.0, 0.1, -1.0).normalize(), 0.5),
            (Vec3::X, 0.0),
            (Vec3::X, -1.0),
        ]
        .into_iter()
        .chain((0..20).map(|_| (rng.dir(), 2.0 * rng.next_f32() as f64 - 1.0)))
        {
            let cap = |d: Vec3| d.dot(axis) as f64 >= cos;
            let all = ProjectionMap::build(128, 256, cap);
            let within = ProjectionMap::build_within(128, 256, Some((axis, cos)), cap);
            assert_eq!(
                all.as_ref().map(|m| (&m.mask, &m.marked)),
                within.as_ref().map(|m| (&m.mask, &m.marked)),
                "axis {axis}, cos {cos}"
            );
        }
        let cap = |d: Vec3| d.dot(Vec3::Z) >= 0.9;
        let narrower = ProjectionMap::build_within(128, 256, Some((Vec3::Z, 0.95)), cap);
        assert_ne!(
            narrower.map(|m| m.marked),
            ProjectionMap::build(128, 256, cap).map(|m| m.marked)
        );
    }
}
