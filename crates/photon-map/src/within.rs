//! Range search: every photon within a radius of a point (the pixel-footprint estimate's
//! query: the photons of a disc or ball, all of them, not the N nearest). The same traversal
//! and pruning as the N-nearest search, with a fixed radius, in every layout; photons at
//! exactly the radius are excluded (strict `<`), as there.

use crate::map::PhotonMap;
use crate::nearest::{cell_dist2, dist2, prefetch_range};
use crate::photon::Photon;

/// The traversal stacks of range searches, owned by the caller and reused: no allocation per
/// query once they have grown to the tree's depth.
#[derive(Default)]
pub struct RangeSearch {
    nodes: Vec<u32>,
    ranges: Vec<(u32, u32, [f32; 3])>,
}

impl RangeSearch {
    pub fn new() -> RangeSearch {
        RangeSearch {
            nodes: Vec::with_capacity(64),
            ranges: Vec::with_capacity(64),
        }
    }
}

impl PhotonMap {
    /// Calls `visit(photon, squared distance)` for every photon whose squared distance to `x`
    /// is below `max_dist2`, in no particular order. A NaN or negative radius finds nothing.
    pub fn for_each_within(
        &self,
        x: glam::Vec3,
        max_dist2: f32,
        scratch: &mut RangeSearch,
        mut visit: impl FnMut(&Photon, f32),
    ) {
        if max_dist2.is_nan() || max_dist2 <= 0.0 {
            return;
        }
        let photons = self.photons();
        let x = x.to_array();
        match self.layout() {
            crate::TreeLayout::Bucketed => within_bucketed(
                photons,
                self.header().bucket as usize,
                x,
                max_dist2,
                scratch,
                &mut visit,
            ),
            crate::TreeLayout::Heap => within_heap(photons, x, max_dist2, scratch, &mut visit),
            crate::TreeLayout::ArrivalOrder => {
                within_linked(photons, self.links(), x, max_dist2, scratch, &mut visit)
            }
        }
    }
}

fn within_bucketed(
    photons: &[Photon],
    bucket: usize,
    x: [f32; 3],
    r2: f32,
    s: &mut RangeSearch,
    visit: &mut impl FnMut(&Photon, f32),
) {
    let bucket = bucket.max(1);
    s.ranges.clear();
    let (mut lo, mut hi) = (0usize, photons.len());
    let mut off = [0.0f32; 3];
    loop {
        while hi - lo > bucket {
            let mid = lo + (hi - lo) / 2;
            prefetch_range(photons, bucket, lo, mid);
            prefetch_range(photons, bucket, mid + 1, hi);
            let p = &photons[mid];
            let d2 = dist2(p.position, x);
            if d2 < r2 {
                visit(p, d2);
            }
            let axis = p.axis().min(2);
            let delta = x[axis] - p.position[axis];
            let (near, far) = if delta < 0.0 {
                ((lo, mid), (mid + 1, hi))
            } else {
                ((mid + 1, hi), (lo, mid))
            };
            let mut far_off = off;
            far_off[axis] = delta;
            if far.0 < far.1 && cell_dist2(far_off) < r2 {
                s.ranges.push((far.0 as u32, far.1 as u32, far_off));
            }
            (lo, hi) = near;
        }
        if let Some(&(a, b, _)) = s.ranges.last() {
            prefetch_range(photons, bucket, a as usize, b as usize);
        }
        for p in &photons[lo..hi] {
            let d2 = dist2(p.position, x);
            if d2 < r2 {
                visit(p, d2);
            }
        }
        match s.ranges.pop() {
            None => return,
            Some((a, b, o)) => (lo, hi, off) = (a as usize, b as usize, o),
        }
    }
}

fn within_heap(
    photons: &[Photon],
    x: [f32; 3],
    r2: f32,
    s: &mut RangeSearch,
    visit: &mut impl FnMut(&Photon, f32),
) {
    let n = photons.len();
    s.nodes.clear();
    if n == 0 {
        return;
    }
    s.nodes.push(1);
    while let Some(i) = s.nodes.pop() {
        let mut i = i as usize;
        while i <= n {
            let p = &photons[i - 1];
            let d2 = dist2(p.position, x);
            if d2 < r2 {
                visit(p, d2);
            }
            if 2 * i > n {
                break;
            }
            let axis = p.axis().min(2);
            let delta = x[axis] - p.position[axis];
            let (near, far) = if delta < 0.0 {
                (2 * i, 2 * i + 1)
            } else {
                (2 * i + 1, 2 * i)
            };
            if far <= n && delta * delta < r2 {
                s.nodes.push(far as u32);
            }
            i = near;
        }
    }
}

fn within_linked(
    photons: &[Photon],
    links: &[[u32; 2]],
    x: [f32; 3],
    r2: f32,
    s: &mut RangeSearch,
    visit: &mut impl FnMut(&Photon, f32),
) {
    s.nodes.clear();
    if photons.is_empty() {
        return;
    }
    s.nodes.push(0);
    while let Some(mut i) = s.nodes.pop() {
        while i != u32::MAX {
            let p = &photons[i as usize];
            let d2 = dist2(p.position, x);
            if d2 < r2 {
                visit(p, d2);
            }
            let [l, r] = links[i as usize];
            let axis = p.axis().min(2);
            let delta = x[axis] - p.position[axis];
            let (near, far) = if delta < 0.0 { (l, r) } else { (r, l) };
            if far != u32::MAX && delta * delta < r2 {
                s.nodes.push(far);
            }
            i = near;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nearest::tests::{photon, point_set};
    use glam::Vec3;
    use proptest::prelude::*;

    fn brute(photons: &[Photon], x: [f32; 3], r2: f32) -> Vec<(u32, u32)> {
        let mut v: Vec<(u32, u32)> = photons
            .iter()
            .map(|p| (dist2(p.position, x), p))
            .filter(|(d, _)| *d < r2)
            .map(|(d, p)| {
                (
                    d.to_bits(),
                    p.position[0].to_bits() ^ p.position[2].to_bits(),
                )
            })
            .collect();
        v.sort();
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        #[test]
        fn every_layout_finds_exactly_the_brute_force_set(
            pts in point_set(),
            queries in prop::collection::vec([-2.5f32..2.5, -0.5f32..0.5, -2.5f32..2.5], 1..8),
            r in prop_oneof![Just(f32::INFINITY), 0.0f32..3.0, 0.0f32..0.05],
        ) {
            let photons: Vec<Photon> = pts.iter().map(|&p| photon(p)).collect();
            let maps = [
                PhotonMap::balanced_in_memory(photons.clone(), 1),
                PhotonMap::bucketed_in_memory(photons.clone(), 1),
                PhotonMap::bucketed_in_memory_with(photons.clone(), 1, 1),
                PhotonMap::bucketed_in_memory_with(photons.clone(), 1, 5),
                PhotonMap::unbalanced_in_memory(photons.clone(), 1),
            ];
            let mut s = RangeSearch::new();
            for map in &maps {
                for q in &queries {
                    let qs = [*q, pts.first().copied().unwrap_or(*q)];
                    for q in qs {
                        let r2 = r * r;
                        let mut got = Vec::new();
                        map.for_each_within(Vec3::from_array(q), r2, &mut s, |p, d| {
                            assert_eq!(dist2(p.position, q), d);
                            got.push((d.to_bits(), p.position[0].to_bits() ^ p.position[2].to_bits()));
                        });
                        got.sort();
                        prop_assert_eq!(got, brute(map.photons(), q, r2));
                    }
                }
            }
        }
    }

    #[test]
    fn empty_maps_and_bad_radii_find_nothing() {
        let mut s = RangeSearch::new();
        let mut count = 0;
        let empty = PhotonMap::bucketed_in_memory(Vec::new(), 0);
        empty.for_each_within(Vec3::ZERO, 1.0, &mut s, |_, _| count += 1);
        let one = PhotonMap::bucketed_in_memory(vec![photon([0.0; 3])], 1);
        for r2 in [f32::NAN, -1.0, 0.0] {
            one.for_each_within(Vec3::ZERO, r2, &mut s, |_, _| count += 1);
        }
        assert_eq!(count, 0);
        one.for_each_within(Vec3::ZERO, 1e-30, &mut s, |_, _| count += 1);
        assert_eq!(count, 1);
    }
}
