//! The order photons of a batch are traced in: by light, then along a Morton curve over the
//! photons' points of the unit square (the low-discrepancy sequence's two numbers, to a 65536
//! x 65536 grid; [`point_key`]), or over the octahedral map of their directions ([`key`]; the
//! random sequence, and scenes where the point order is the worse, see
//! `run::keyed_by_point`); in photon order within a cell. Photons traced one after
//! another (and the tasks of a thread) then follow neighbouring rays through the same BVH
//! nodes and triangles, and the same cells of a light buffer. The emission maps the square to
//! directions continuously almost everywhere (`Aim::sample_at`), so close points are close
//! directions; and a point is known from the photon's number alone, so such a photon can be
//! emitted when it is traced, in this order, instead of being emitted in photon order and kept
//! (72 bytes) until then: ring 3248 -> 3046 instructions a photon. Where that pays is
//! `run::keyed_by_point`.
//!
//! The low-discrepancy emission spreads consecutive photon numbers as far apart as it can,
//! which is the worst order for the caches: on `sphere`, tracing a batch of 65536 photons in
//! this order is about 1.3 to 1.5 times faster than in photon order. Each photon is traced on
//! its own (its random numbers are its own stream), so the order changes no result; the
//! photons are written in photon order.

use glam::Vec3;

/// The sort key of the photon at `place` (below 2^16) in its block, emitted by light `light`
/// along `direction`: light (16 bits; lights past 65534 share 65534), direction (32), place
/// (16). Keys are distinct and never [`NO_KEY`], so the order is a function of the photons
/// alone.
pub fn key(light: usize, direction: Vec3, place: usize) -> u64 {
    let light = light.min(LIGHTS_KEYED) as u64;
    (light << 48) | ((direction_key(direction) as u64) << 16) | place as u64
}

/// The largest light field of a [`key`]: the one above is [`NO_KEY`]'s.
const LIGHTS_KEYED: usize = 0xfffe;

/// The key of a photon its light does not emit (larger than every [`key`]).
pub const NO_KEY: u64 = u64::MAX;

/// The sort key of the photon at `place` (below 2^16) in its block, of light plan `light`,
/// whose point of the unit square is `point` (64-bit fixed point): light (16 bits; lights past
/// 65534 share 65534), the Morton code of the point's top 16 bits a coordinate (32), place
/// (16). Distinct and never [`NO_KEY`], as [`key`]'s.
pub fn point_key(light: usize, point: [u64; 2], place: usize) -> u64 {
    let light = light.min(LIGHTS_KEYED) as u64;
    let [u, v] = point.map(|x| spread((x >> 48) as u32) as u64);
    (light << 48) | ((u | (v << 1)) << 16) | place as u64
}

/// The place in its block of the photon of `key`.
pub fn place(key: u64) -> usize {
    (key & 0xffff) as usize
}

/// Bits per octahedral coordinate in [`direction_key`].
const BITS: u32 = 16;

/// A key whose order is a Morton (Z-order) curve over the octahedral map of unit `d`: close
/// keys are close directions. Non-finite directions get the largest key.
pub fn direction_key(d: Vec3) -> u32 {
    let l1 = d.x.abs() + d.y.abs() + d.z.abs();
    if !(l1.is_finite() && l1 > 0.0) {
        return u32::MAX;
    }
    let (x, y) = (d.x / l1, d.y / l1);
    // The lower hemisphere folds onto the corners of the square.
    let (u, v) = if d.z < 0.0 {
        ((1.0 - y.abs()).copysign(x), (1.0 - x.abs()).copysign(y))
    } else {
        (x, y)
    };
    let max = ((1u32 << BITS) - 1) as f32;
    let q = |a: f32| ((a * 0.5 + 0.5).clamp(0.0, 1.0) * max) as u32;
    spread(q(u)) | (spread(q(v)) << 1)
}

/// What [`sort`] orders keys by: the light and the direction key (all but the place).
pub fn cell(key: u64) -> u64 {
    key >> CELL_SHIFT
}

/// The lowest bit of a key that [`cell`] keeps.
const CELL_SHIFT: u32 = 16;
/// The bytes of a key [`sort`] orders by.
const DIGITS: usize = (64 - CELL_SHIFT as usize) / 8;

/// Sorts `keys` (made in photon order) by [`cell`]: by light and direction key, stably, so
/// keys of the same light and direction cell stay in photon order: the order is a function of
/// the keys alone. A least significant digit radix sort, a byte a pass over the keys' upper 48
/// bits, skipping the bytes all keys share (with one light, its two bytes): four passes and a
/// count. Sorting by the top 16 bits of the direction only (a 256 x 256 grid, two passes: on
/// `sphere` about 100 photons a cell in the cone of a block, in photon order, so scattered over
/// a cell) ran 30 instructions a photon fewer but took 1.05x the time on `sphere` (interleaved
/// pairs): the finer order reads fewer cache lines a photon (1.3 fewer L1 misses) and
/// mispredicts fewer branches (1.7 fewer). The standard sort of the whole keys was about 300
/// instructions a photon on `sphere`. `spare` is scratch.
pub fn sort(keys: &mut Vec<u64>, spare: &mut Vec<u64>) {
    let n = keys.len();
    if n < 2 {
        return;
    }
    let mut counts = [[0u32; 256]; DIGITS];
    for &k in keys.iter() {
        for (d, c) in counts.iter_mut().enumerate() {
            c[(k >> (CELL_SHIFT as usize + 8 * d)) as usize & 255] += 1;
        }
    }
    spare.clear();
    spare.resize(n, 0);
    for (d, c) in counts.iter().enumerate() {
        let shift = CELL_SHIFT as usize + 8 * d;
        if c[(keys[0] >> shift) as usize & 255] as usize == n {
            continue;
        }
        let mut at = [0usize; 256];
        let mut sum = 0;
        for (a, &c) in at.iter_mut().zip(c) {
            *a = sum;
            sum += c as usize;
        }
        for &k in keys.iter() {
            let b = (k >> shift) as usize & 255;
            spare[at[b]] = k;
            at[b] += 1;
        }
        std::mem::swap(keys, spare);
    }
}

/// The low 16 bits of `x` moved to the even bits.
fn spread(x: u32) -> u32 {
    let mut x = x & 0xffff;
    x = (x | (x << 8)) & 0x00ff_00ff;
    x = (x | (x << 4)) & 0x0f0f_0f0f;
    x = (x | (x << 2)) & 0x3333_3333;
    (x | (x << 1)) & 0x5555_5555
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z).normalize()
    }

    /// The radix sort is the stable sort by the upper 48 bits, for one light (its bytes
    /// shared, skipped) and for several, with many keys in the same cell.
    #[test]
    fn sort_is_the_stable_sort_by_light_and_cell() {
        let mut rng = crate::rng::PhotonRng::new(3, 0);
        for (lights, n) in [(1, 0), (1, 1), (1, 5000), (3, 5000), (300, 20000)] {
            let keys: Vec<u64> = (0..n)
                .map(|i| {
                    // Some directions repeat: equal cells, whose keys must keep their order.
                    let d = if i % 7 == 0 {
                        unit(0.1, -0.2, 0.25)
                    } else {
                        unit(
                            rng.next_f32() - 0.5,
                            rng.next_f32() - 0.5,
                            rng.next_f32() - 0.5,
                        )
                    };
                    let light = (rng.next_f32() * lights as f32) as usize;
                    key(light, d, i)
                })
                .collect();
            let mut want = keys.clone();
            want.sort_by_key(|&k| cell(k));
            let mut got = keys.clone();
            sort(&mut got, &mut Vec::new());
            assert_eq!(got, want, "{lights} lights, {n} keys");
        }
    }

    #[test]
    fn keys_are_below_no_key_at_every_light() {
        for light in [0, 1, 0xfffd, 0xfffe, 0xffff, 1 << 20, usize::MAX] {
            let k = key(light, Vec3::NAN, 0xffff);
            assert!(k < NO_KEY, "light {light}: {k:x}");
            assert_eq!(place(k), 0xffff);
        }
        assert!(cell(key(0xffff, Vec3::Z, 0)) == cell(key(0xfffe, Vec3::Z, 0)));
    }

    #[test]
    fn point_keys_order_by_light_then_along_the_curve() {
        let half = 1u64 << 63;
        let k = |light, u: u64, v: u64, place| point_key(light, [u, v], place);
        assert!(k(0, u64::MAX, u64::MAX, 0xffff) < k(1, 0, 0, 0));
        // The curve's first step is in u, then v, within the first quarter.
        assert!(k(0, 0, 0, 5) < k(0, 1 << 48, 0, 0));
        assert!(k(0, 1 << 48, 0, 0) < k(0, 0, 1 << 48, 0));
        assert!(k(0, half - 1, half - 1, 0) < k(0, half, 0, 0));
        // Below 2^48 the point does not count: the place orders.
        assert_eq!(cell(k(2, 1 << 47, 7, 3)), cell(k(2, 0, 0, 9)));
        assert_eq!(place(k(3, half, half, 0xabc)), 0xabc);
        for light in [0xfffe, 0xffff, usize::MAX] {
            assert!(k(light, u64::MAX, u64::MAX, 0xffff) < NO_KEY);
        }
    }

    #[test]
    fn spread_interleaves() {
        assert_eq!(spread(0xffff), 0x5555_5555);
        assert_eq!(spread(0b101), 0b10001);
    }

    #[test]
    fn nearby_directions_get_nearby_keys_and_opposite_ones_do_not() {
        let a = direction_key(unit(0.3, 0.4, 0.8));
        let b = direction_key(unit(0.3001, 0.4, 0.8));
        let c = direction_key(unit(-0.3, -0.4, -0.8));
        assert!(a.abs_diff(b) < 1 << 12, "{a} {b}");
        assert!(a.abs_diff(c) > 1 << 28, "{a} {c}");
        // The poles and the equator are all distinct and in range.
        let keys: Vec<u32> = [Vec3::Z, -Vec3::Z, Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y]
            .map(direction_key)
            .to_vec();
        for (i, k) in keys.iter().enumerate() {
            assert!(keys[i + 1..].iter().all(|o| o != k), "{keys:?}");
        }
        assert_eq!(direction_key(Vec3::NAN), u32::MAX);
        assert_eq!(direction_key(Vec3::ZERO), u32::MAX);
    }
}
