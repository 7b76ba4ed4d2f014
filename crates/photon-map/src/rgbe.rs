//! Ward's RGBE: three 8-bit mantissas sharing one 8-bit exponent ("Real Pixels", Graphics
//! Gems II). Channel error at most 1/128 of the largest channel (1/85 with the unbiased
//! dithered encoding); range about 1e-38 .. 1.7e38.
//!
//! Bad input policy: the encoder clamps. Negative and NaN channels become 0, +Inf and values
//! above the largest representable one (about 1.7e38) become that value, values below about
//! 2^-127 relative scale flush to 0. Every 4-byte pattern decodes to finite, non-negative
//! values, so no photon (nor a corrupted file) can carry NaN or Inf. Tracers that want to
//! count such paths should test `power.is_finite()` before encoding.

use glam::Vec3;

/// Largest encodable channel: mantissa byte 255 at the largest exponent (2^127 - 2^119).
const MAX_VALUE: f32 = f32::from_bits(0x7eff_0000); // 255 * 2^119

/// 2^e in f64 for e in the range used here (|e| < 1000).
fn exp2i(e: i32) -> f64 {
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// Encodes RGB power as RGBE (clamping bad input as described in the module docs).
pub fn encode_rgbe(c: Vec3) -> [u8; 4] {
    let Some((c, e)) = shared_exponent(c) else {
        return [0; 4];
    };
    let scale = exp2i(8 - e);
    // The channels are clamped to [0, MAX_VALUE]: `as u8` is floor, saturating at 255.
    let m = c.map(|x| (x as f64 * scale) as u8);
    [m[0], m[1], m[2], (e + 128) as u8]
}

/// Encodes RGB power as RGBE with stochastic rounding: `u` in [0, 1) is a uniform random
/// number (the tracer's, so the output stays deterministic). Truncating or rounding to the
/// nearest step is biased by up to 1/256 of the value, the same bias for every photon of equal
/// power, so a scene scaled by 1e-3 would render 0.2% brighter or darker than at scale 1. With
/// the dither every channel's decoded value is unbiased, E[decode] = c, at the same 20 bytes:
///
/// - a channel y (in steps of the shared exponent) decodes to 0 or to m + 0.5, m = 1..=255; it
///   is encoded as one of the two decodable values around it, with the probabilities that make
///   the mean y: between m - 0.5 and m + 0.5 above 1.5 steps, between 0 and 1.5 below (so a
///   channel a thousand times weaker than the largest, under one step, is kept on average:
///   rounding would drop it);
/// - when the largest channel is in the top half-step of its mantissa (y in (255.5, 256)),
///   where its upper neighbour would need mantissa 256, the encoding carries into the next
///   exponent (y / 2 in (127.75, 128), between 127.5 and 128.5).
///
/// Each encoding is within one step of the input, 1.5 steps for a channel under 1.5 steps; a
/// step is at most 1/127.75 of the largest channel, so every channel is within 1/85 of it.
pub fn encode_rgbe_dithered(c: Vec3, u: f32) -> [u8; 4] {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0) as f64
    } else {
        0.5
    };
    let Some((c, mut e)) = shared_exponent(c) else {
        return [0; 4];
    };
    let largest = c[0].max(c[1]).max(c[2]) as f64;
    if largest * exp2i(8 - e) > 255.5 {
        e += 1;
    }
    let scale = exp2i(8 - e);
    let dither = |y: f64| -> u8 {
        if y < 1.5 {
            u8::from(u * 1.5 < y)
        } else {
            // floor(y - 0.5 + u) + 0.5 has mean y; at most 255 since y <= 255.5 here. The
            // argument is at least 1, so `as u8` is the floor (and saturates at 255).
            (y - 0.5 + u) as u8
        }
    };
    let m = c.map(|x| dither(x as f64 * scale));
    [m[0], m[1], m[2], (e + 128) as u8]
}

/// The clamped channels and the largest one's exponent e (largest = m 2^e, m in [0.5, 1)), so
/// that in steps of 2^(e - 8) it lies in [128, 256); None when it is below the normal range.
/// The top exponent, e = 127, stays at most 127 after the dithered encoder's carry: the
/// clamped largest channel, 255 x 2^119, is then 255 steps.
fn shared_exponent(c: Vec3) -> Option<([f32; 3], i32)> {
    // `max(0)` maps NaN to 0 too (f32::max returns the non-NaN operand; clamp would keep NaN).
    #[allow(clippy::manual_clamp)]
    let c = c.to_array().map(|v| v.max(0.0).min(MAX_VALUE));
    let v = c[0].max(c[1]).max(c[2]);
    if v < f32::MIN_POSITIVE {
        return None;
    }
    // v = m * 2^e with m in [0.5, 1): e from the IEEE exponent field (v is normal here).
    let e = ((v.to_bits() >> 23) & 0xff) as i32 - 126;
    Some((c, e))
}

/// Decodes RGBE; a zero mantissa decodes to exactly 0, others to the middle of their step.
pub fn decode_rgbe(rgbe: [u8; 4]) -> Vec3 {
    if rgbe[3] == 0 {
        return Vec3::ZERO;
    }
    let f = exp2i(rgbe[3] as i32 - (128 + 8));
    let ch = |m: u8| {
        if m == 0 {
            0.0
        } else {
            ((m as f64 + 0.5) * f) as f32
        }
    };
    Vec3::new(ch(rgbe[0]), ch(rgbe[1]), ch(rgbe[2]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn check_round_trip(c: Vec3) {
        let d = decode_rgbe(encode_rgbe(c));
        let max = c.max_element();
        if max < f32::MIN_POSITIVE {
            // Below the normal range: flushed to zero (documented).
            assert_eq!(d, Vec3::ZERO);
            return;
        }
        for i in 0..3 {
            assert!(
                (d[i] - c[i]).abs() <= max / 128.0,
                "{c:?} -> {d:?}: channel {i} off by more than 1/128 of {max}"
            );
        }
        assert!(d.is_finite());
    }

    #[test]
    fn magnitudes_from_1e_minus_30_to_1e30() {
        for k in -30..=30 {
            for m in [1.0f32, 1.5, 2.0, 3.7, 9.99] {
                let v = m * 10f32.powi(k);
                check_round_trip(Vec3::new(v, v * 0.3, v * 0.01));
                check_round_trip(Vec3::new(v * 0.7, v, 0.0));
                check_round_trip(Vec3::splat(v));
            }
        }
    }

    #[test]
    fn dithered_encoding_keeps_the_bounds_and_is_unbiased() {
        for k in -30..=30 {
            let v = 3.718 * 10f32.powi(k);
            let c = Vec3::new(v, v * 0.6, v * 0.01);
            let n = 4096;
            let mut sum = glam::DVec3::ZERO;
            for i in 0..n {
                let u = (i as f32 + 0.5) / n as f32;
                let d = decode_rgbe(encode_rgbe_dithered(c, u));
                // Within one step (at most v / 127.75) of the input; 1.5 steps for a channel
                // under 1.5 steps (the blue one here, at some scales), which decodes to 0 or
                // 1.5 steps: nothing closer keeps it unbiased.
                for j in 0..3 {
                    let bound = if c[j] >= v / 85.0 {
                        v / 127.75
                    } else {
                        v / 85.0
                    };
                    assert!((d[j] - c[j]).abs() <= bound, "{c:?} -> {d:?}");
                }
                sum += d.as_dvec3();
            }
            let mean = sum / n as f64;
            // Plain encoding is off by up to 1/256 here; dithered, only by the u grid's step
            // (1/n of the two neighbours' spacing, at most 1.5 steps for the weak channel).
            for j in 0..3 {
                let rel = (mean[j] - c[j] as f64).abs() / c[j] as f64;
                let bound = if j < 2 {
                    2e-5
                } else {
                    1.5 / 1.28 / n as f64 + 1e-6
                };
                assert!(
                    rel < bound,
                    "{c:?}: dithered mean {mean:?}, relative bias {rel:e}"
                );
            }
        }
        // The same clamping as the plain encoder.
        for u in [0.0, 0.5, 0.999_999, f32::NAN] {
            assert_eq!(encode_rgbe_dithered(Vec3::ZERO, u), [0; 4]);
            assert!(decode_rgbe(encode_rgbe_dithered(Vec3::splat(f32::NAN), u)).is_finite());
            assert!(decode_rgbe(encode_rgbe_dithered(Vec3::splat(f32::INFINITY), u)).is_finite());
        }
    }

    /// The mean of `n` dithered encodings of `c` (u on a stratified grid) against `c`: every
    /// channel unbiased, the weak ones (below 1.5 steps of the largest, down to 1e-4 of it)
    /// and a largest channel in the top half-step of its mantissa (scaled value in
    /// [255.5, 256)) included. Over the grid the mean is exact to the grid's resolution: one
    /// grid step (1/n) of the two neighbours' spacing (at most 1.5 steps of at most
    /// v / 127.75), plus the f32 decoding's rounding.
    #[test]
    fn dithered_mean_is_the_input_for_every_channel_down_to_1e_minus_4_of_the_largest() {
        let n = 1u32 << 14;
        let mut worst = 0.0f64;
        for exp in [-30i32, 0, 30] {
            let unit = 2f64.powi(exp);
            // The largest channel at these scaled values (in steps of its exponent): the
            // bottom of a mantissa, the middle, just under and inside the top half-step.
            for y_max in [128.0f64, 150.3, 201.7, 255.4, 255.5, 255.6, 255.9, 255.999] {
                let v = (y_max / 256.0 * unit) as f32;
                for ratio in [1.0f32, 0.7, 0.1, 0.0117, 0.0059, 1e-3, 3e-4, 1e-4] {
                    for weak in [0, 2] {
                        let mut c = Vec3::splat(v * 0.5);
                        c[weak] = v * ratio;
                        c[(weak + 1) % 3] = v;
                        let mut sum = glam::DVec3::ZERO;
                        for i in 0..n {
                            let u = (i as f32 + 0.5) / n as f32;
                            sum += decode_rgbe(encode_rgbe_dithered(c, u)).as_dvec3();
                        }
                        let mean = sum / n as f64;
                        for j in 0..3 {
                            let x = c[j] as f64;
                            let bound = 1.5 * (v as f64 / 127.75) / n as f64 + 1e-7 * x;
                            let err = (mean[j] - x).abs();
                            worst = worst.max(err / x);
                            assert!(
                                err <= bound,
                                "{c:?} channel {j} (ratio {ratio}, y_max {y_max}): mean {} vs {x}, relative {:e}",
                                mean[j],
                                err / x
                            );
                        }
                    }
                }
            }
        }
        eprintln!("worst relative bias of the mean: {worst:e}");
    }

    #[test]
    fn largest_value_is_mantissa_255_at_the_top_exponent() {
        assert_eq!(MAX_VALUE as f64, 255.0 * 2f64.powi(119));
        assert_eq!(encode_rgbe(Vec3::splat(MAX_VALUE)), [255, 255, 255, 255]);
    }

    #[test]
    fn zero_stays_zero_and_single_channels_survive() {
        assert_eq!(decode_rgbe(encode_rgbe(Vec3::ZERO)), Vec3::ZERO);
        for i in 0..3 {
            for v in [1e-30f32, 1.0, 1e30] {
                let mut c = Vec3::ZERO;
                c[i] = v;
                let d = decode_rgbe(encode_rgbe(c));
                for j in 0..3 {
                    if j == i {
                        assert!((d[j] - v).abs() <= v / 128.0, "{c:?} -> {d:?}");
                    } else {
                        assert_eq!(d[j], 0.0, "{c:?} -> {d:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn bad_input_is_clamped_never_nan_or_inf() {
        let cases = [
            Vec3::new(f32::NAN, 1.0, 2.0),
            Vec3::new(f32::INFINITY, 1.0, 2.0),
            Vec3::new(-1.0, 1.0, 2.0),
            Vec3::splat(f32::NEG_INFINITY),
            Vec3::splat(f32::MAX),
            Vec3::splat(f32::NAN),
            Vec3::splat(1e-40),
        ];
        for c in cases {
            let d = decode_rgbe(encode_rgbe(c));
            assert!(d.is_finite() && d.min_element() >= 0.0, "{c:?} -> {d:?}");
        }
        // NaN and negative become 0; Inf becomes the largest value.
        let d = decode_rgbe(encode_rgbe(Vec3::new(f32::NAN, -3.0, f32::INFINITY)));
        assert_eq!((d.x, d.y), (0.0, 0.0));
        assert!(d.z > 1e38);
    }

    proptest! {
        #[test]
        fn every_pattern_decodes_finite(b in any::<[u8; 4]>()) {
            let d = decode_rgbe(b);
            prop_assert!(d.is_finite() && d.min_element() >= 0.0);
        }

        #[test]
        fn random_round_trip(r in 0.0f32..1.0, g in 0.0f32..1.0, b in 0.0f32..1.0, k in -38i32..38) {
            let s = 10f32.powi(k);
            let c = Vec3::new(r, g, b) * s;
            if c.is_finite() {
                check_round_trip(c);
            }
        }
    }
}
