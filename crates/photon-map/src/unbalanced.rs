//! The paper's comparison: a kd-tree built on the fly in arrival order, each photon inserted
//! below the leaf its position reaches (as a photon map built while tracing would be). The
//! 20-byte records stay as they are; the child links live in a side array of 8 bytes per
//! photon. A new node splits along the axis in which it differs most from its parent (an
//! online choice that never splits along a plane all photons share, such as a floor).

use crate::photon::Photon;

pub const NO_CHILD: u32 = u32::MAX;

/// Photons whose descents run interleaved (see `build_unbalanced`).
const BATCH: usize = 16;

/// Which child of `p` a photon at `x` goes to (0 left, 1 right).
#[inline(always)]
fn side(p: &Photon, x: &[f32; 3]) -> usize {
    let axis = p.axis();
    (x[axis] >= p.position[axis]) as usize
}

/// Descends from `node` and attaches photon `new` at the first empty child slot.
fn attach(photons: &mut [Photon], links: &mut [[u32; 2]], new: usize, mut node: usize) {
    let x = photons[new].position;
    loop {
        let s = side(&photons[node], &x);
        let child = links[node][s];
        if child == NO_CHILD {
            links[node][s] = new as u32;
            let p = photons[node].position;
            let d = [
                (x[0] - p[0]).abs(),
                (x[1] - p[1]).abs(),
                (x[2] - p[2]).abs(),
            ];
            let axis = if d[0] >= d[1] && d[0] >= d[2] {
                0
            } else if d[1] >= d[2] {
                1
            } else {
                2
            };
            photons[new].set_axis(axis);
            return;
        }
        node = child as usize;
    }
}

/// Builds the arrival-order tree over `photons` (sets each node's axis in its flags) and
/// returns the links: `links[i] = [left, right]`, `NO_CHILD` for none, root = photon 0.
/// Expected O(n log n) for random arrival order; O(n^2) for adversarial (sorted) input,
/// which is the point of the paper's comparison.
///
/// The result is exactly that of inserting one photon after the other. For speed, the
/// descents of BATCH consecutive photons first run interleaved through the tree as it was
/// before them (independent, so their cache misses overlap), then each photon, in arrival
/// order, continues from where its descent stopped: the tree only grows at empty child
/// slots, so that is where its sequential descent would have passed too.
pub fn build_unbalanced(photons: &mut [Photon]) -> Vec<[u32; 2]> {
    let n = photons.len();
    assert!(n < NO_CHILD as usize, "too many photons for u32 links");
    let mut links = vec![[NO_CHILD; 2]; n];
    if n == 0 {
        return links;
    }
    photons[0].set_axis(0);
    let mut start = 1;
    while start < n {
        let len = BATCH.min(n - start);
        let mut at = [0usize; BATCH];
        let mut running = len;
        let mut done = [false; BATCH];
        while running > 0 {
            for j in 0..len {
                if done[j] {
                    continue;
                }
                let x = photons[start + j].position;
                let child = links[at[j]][side(&photons[at[j]], &x)];
                if child == NO_CHILD {
                    done[j] = true;
                    running -= 1;
                } else {
                    at[j] = child as usize;
                }
            }
        }
        for (j, &node) in at.iter().enumerate().take(len) {
            attach(photons, &mut links, start + j, node);
        }
        start += len;
    }
    links
}

/// Checks the links form a tree rooted at 0 covering every photon exactly once, and that
/// every node lies inside its ancestors' split planes. Returns the offending photon index.
pub(crate) fn check_linked(
    photons: &[Photon],
    links: &[[u32; 2]],
) -> Result<(), (usize, &'static str)> {
    let n = photons.len();
    if n == 0 {
        return Ok(());
    }
    let mut seen = vec![0u64; n.div_ceil(64)];
    let mut visited = 0usize;
    let mut stack: Vec<(u32, [f32; 3], [f32; 3])> =
        vec![(0, [f32::NEG_INFINITY; 3], [f32::INFINITY; 3])];
    while let Some((i, lo, hi)) = stack.pop() {
        let i = i as usize;
        if i >= n {
            return Err((i, "is a link beyond the photon array"));
        }
        if seen[i / 64] & (1 << (i % 64)) != 0 {
            return Err((i, "is linked twice (not a tree)"));
        }
        seen[i / 64] |= 1 << (i % 64);
        visited += 1;
        let p = &photons[i];
        if !(0..3).all(|k| p.position[k] >= lo[k] && p.position[k] <= hi[k]) {
            return Err((i, "is outside its subtree's split planes"));
        }
        let [l, r] = links[i];
        if l == NO_CHILD && r == NO_CHILD {
            continue;
        }
        let axis = p.axis();
        if axis > 2 {
            return Err((i, "is an inner node without a split axis"));
        }
        let s = p.position[axis];
        if l != NO_CHILD {
            let mut h = hi;
            h[axis] = s;
            stack.push((l, lo, h));
        }
        if r != NO_CHILD {
            let mut l2 = lo;
            l2[axis] = s;
            stack.push((r, l2, hi));
        }
    }
    if visited != n {
        return Err((visited, "photons are not reachable from the root"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The plain one-after-the-other insertion the batched build must reproduce.
    fn sequential(photons: &mut [Photon]) -> Vec<[u32; 2]> {
        let n = photons.len();
        let mut links = vec![[NO_CHILD; 2]; n];
        if n > 0 {
            photons[0].set_axis(0);
        }
        for new in 1..n {
            attach(photons, &mut links, new, 0);
        }
        links
    }

    #[test]
    fn batched_build_is_the_sequential_tree() {
        for n in [0usize, 1, 2, 15, 16, 17, 100, 5000] {
            let ps: Vec<Photon> = (0..n as u32)
                .map(|i| {
                    let h = i.wrapping_mul(2_654_435_761);
                    // Planar, with duplicates and a clustered part.
                    let x = if i % 3 == 0 {
                        0.5
                    } else {
                        (h % 1000) as f32 * 0.001
                    };
                    Photon::new(
                        Vec3::new(x, 0.0, ((h >> 12) % 97) as f32),
                        Vec3::ONE,
                        Vec3::Y,
                    )
                })
                .collect();
            let (mut a, mut b) = (ps.clone(), ps);
            assert_eq!(build_unbalanced(&mut a), sequential(&mut b), "n = {n}");
            assert_eq!(a, b);
            assert!(check_linked(&a, &build_unbalanced(&mut a.clone())).is_ok());
        }
    }
}
