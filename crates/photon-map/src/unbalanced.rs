//! The paper's comparison: a kd-tree built on the fly in arrival order, each photon inserted
//! below the leaf its position reaches (as a photon map built while tracing would be). The
//! 20-byte records stay as they are; the child links live in a side array of 8 bytes per
//! photon. A new node splits along the axis in which it differs most from its parent (an
//! online choice that never splits along a plane all photons share, such as a floor).

use crate::photon::Photon;

pub const NO_CHILD: u32 = u32::MAX;

/// Builds the arrival-order tree over `photons` (sets each node's axis in its flags) and
/// returns the links: `links[i] = [left, right]`, `NO_CHILD` for none, root = photon 0.
/// Expected O(n log n) for random arrival order; O(n^2) for adversarial (sorted) input,
/// which is the point of the paper's comparison.
pub fn build_unbalanced(photons: &mut [Photon]) -> Vec<[u32; 2]> {
    let n = photons.len();
    assert!(n < NO_CHILD as usize, "too many photons for u32 links");
    let mut links = vec![[NO_CHILD; 2]; n];
    if n == 0 {
        return links;
    }
    photons[0].set_axis(0);
    for new in 1..n {
        let x = photons[new].position;
        let mut node = 0usize;
        loop {
            let p = &photons[node];
            let axis = p.axis();
            let side = (x[axis] >= p.position[axis]) as usize;
            let child = links[node][side];
            if child == NO_CHILD {
                links[node][side] = new as u32;
                let d = [
                    (x[0] - p.position[0]).abs(),
                    (x[1] - p.position[1]).abs(),
                    (x[2] - p.position[2]).abs(),
                ];
                let axis = if d[0] >= d[1] && d[0] >= d[2] {
                    0
                } else if d[1] >= d[2] {
                    1
                } else {
                    2
                };
                photons[new].set_axis(axis);
                break;
            }
            node = child as usize;
        }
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
