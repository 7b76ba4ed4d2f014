//! Ward's RGBE: three 8-bit mantissas sharing one 8-bit exponent ("Real Pixels", Graphics
//! Gems II). Channel error at most 1/128 of the largest channel; range about 1e-38 .. 1.7e38.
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
    encode_with(c, f64::floor)
}

/// Encodes RGB power as RGBE with stochastic rounding: `u` in [0, 1) is a uniform random
/// number (the tracer's, so the output stays deterministic). Truncating or rounding to the
/// nearest step is biased by up to 1/256 of the value, the same bias for every photon of equal
/// power, so a scene scaled by 1e-3 would render 0.2% brighter or darker than at scale 1. With
/// the dither the decoded value is unbiased: E[decode] = c (but in the top half-step of a
/// mantissa and below 1.5 steps), each channel still within 1/128 of the largest, at the same
/// 20 bytes.
pub fn encode_rgbe_dithered(c: Vec3, u: f32) -> [u8; 4] {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0) as f64
    } else {
        0.5
    };
    // The decoder returns the middle of a step (m + 0.5): floor(y + u - 0.5) + 0.5 has mean y.
    // Below 1.5 steps the plain encoder is kept: a dithered 0 would decode to exactly 0, more
    // than one step off (such channels are under 1.2% of the largest one, the bias negligible).
    encode_with(c, |y| if y < 1.5 { y } else { y + u - 0.5 }.floor())
}

/// The shared encoder: clamping, the shared exponent, and `mantissa` turning a channel in
/// units of the exponent's step into its mantissa byte (before the clamp to 0..=255).
fn encode_with(c: Vec3, mantissa: impl Fn(f64) -> f64) -> [u8; 4] {
    // `max(0)` maps NaN to 0 too (f32::max returns the non-NaN operand; clamp would keep NaN).
    #[allow(clippy::manual_clamp)]
    let c = c.to_array().map(|v| v.max(0.0).min(MAX_VALUE));
    let v = c[0].max(c[1]).max(c[2]);
    if v < f32::MIN_POSITIVE {
        return [0; 4];
    }
    // v = m * 2^e with m in [0.5, 1): e from the IEEE exponent field (v is normal here).
    let e = ((v.to_bits() >> 23) & 0xff) as i32 - 126;
    let scale = exp2i(8 - e);
    let m = c.map(|x| mantissa(x as f64 * scale).clamp(0.0, 255.0) as u8);
    [m[0], m[1], m[2], (e + 128) as u8]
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
                for j in 0..3 {
                    assert!((d[j] - c[j]).abs() <= v / 128.0, "{c:?} -> {d:?}");
                }
                sum += d.as_dvec3();
            }
            let mean = sum / n as f64;
            // Plain encoding is off by up to 1/256 here; dithered, only by the u grid's step.
            for j in 0..2 {
                let rel = (mean[j] - c[j] as f64).abs() / c[j] as f64;
                assert!(
                    rel < 2e-5,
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
