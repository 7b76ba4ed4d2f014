//! The photon: 20 bytes, no pointers (the paper's compact record).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::direction::{decode_direction, encode_direction};
use crate::rgbe::{decode_rgbe, encode_rgbe, encode_rgbe_dithered};

/// The low two bits of `flags`: the kd-tree split axis of this node (0 = x, 1 = y, 2 = z).
pub const AXIS_MASK: u16 = 0b11;
/// Axis value stored for nodes without children (never read by the search).
pub const AXIS_LEAF: u16 = 3;

/// One stored photon. `#[repr(C)]`, 20 bytes, 4-byte aligned, every bit pattern valid
/// (so a memory-mapped file can be viewed as `&[Photon]` without copying).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Photon {
    /// Where the photon landed (world space, metres).
    pub position: [f32; 3],
    /// Power, Ward's RGBE (see [`crate::encode_rgbe`]).
    pub energy: [u8; 4],
    /// Incoming direction, quantised polar angle (see [`crate::encode_direction`]).
    pub theta: u8,
    /// Incoming direction, quantised azimuth.
    pub phi: u8,
    /// Bits 0-1: kd-tree split axis ([`AXIS_MASK`]); bits 2-15: free for the photon's kind
    /// (balancing keeps them).
    pub flags: u16,
}

const _: () = assert!(std::mem::size_of::<Photon>() == 20);
const _: () = assert!(std::mem::align_of::<Photon>() == 4);

impl Photon {
    /// A photon at `position` carrying `power` (RGB watts, per one emitted photon: see the
    /// crate docs on power normalisation), arriving from `incoming`: a unit vector pointing away from
    /// the surface, towards where the photon came from. Negative, NaN or infinite power
    /// channels are clamped by [`crate::encode_rgbe`] (never a NaN/Inf photon); the position
    /// must be finite (the stream writer rejects it otherwise).
    pub fn new(position: Vec3, power: Vec3, incoming: Vec3) -> Photon {
        let (theta, phi) = encode_direction(incoming);
        Photon {
            position: position.to_array(),
            energy: encode_rgbe(power),
            theta,
            phi,
            flags: 0,
        }
    }

    /// As [`Photon::new`], with the power encoded by stochastic rounding
    /// ([`crate::rgbe::encode_rgbe_dithered`]): `u` is a uniform random number in [0, 1).
    /// Tracers use this so that the stored power is unbiased whatever the scene's scale.
    pub fn new_dithered(position: Vec3, power: Vec3, incoming: Vec3, u: f32) -> Photon {
        Photon {
            energy: encode_rgbe_dithered(power, u),
            ..Photon::new(position, Vec3::ZERO, incoming)
        }
    }

    pub fn position(&self) -> Vec3 {
        Vec3::from_array(self.position)
    }

    /// Decoded RGBE power.
    pub fn power(&self) -> Vec3 {
        decode_rgbe(self.energy)
    }

    /// Decoded incoming direction (unit vector, towards where the photon came from).
    pub fn incoming(&self) -> Vec3 {
        decode_direction(self.theta, self.phi)
    }

    /// The kd-tree split axis (0, 1, 2; [`AXIS_LEAF`] for a node without children).
    pub fn axis(&self) -> usize {
        (self.flags & AXIS_MASK) as usize
    }

    /// The flag bits above the axis (the photon's kind; free for the tracer).
    pub fn kind(&self) -> u16 {
        self.flags >> 2
    }

    /// Sets the kind bits (14 bits; higher bits are dropped).
    pub fn with_kind(mut self, kind: u16) -> Photon {
        self.flags = (self.flags & AXIS_MASK) | (kind << 2);
        self
    }

    pub(crate) fn set_axis(&mut self, axis: u16) {
        self.flags = (self.flags & !AXIS_MASK) | (axis & AXIS_MASK);
    }

    /// This photon as stored on disk (little-endian); a no-op on little-endian hosts.
    pub fn to_le(self) -> Photon {
        Photon {
            position: self.position.map(|v| f32::from_bits(v.to_bits().to_le())),
            flags: self.flags.to_le(),
            ..self
        }
    }

    /// The inverse of [`Photon::to_le`].
    pub fn from_le(self) -> Photon {
        Photon {
            position: self
                .position
                .map(|v| f32::from_bits(u32::from_le(v.to_bits()))),
            flags: u16::from_le(self.flags),
            ..self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twenty_bytes_and_fields_round_trip() {
        assert_eq!(std::mem::size_of::<Photon>(), 20);
        let p = Photon::new(
            Vec3::new(1.0, -2.0, 3.5),
            Vec3::new(0.5, 0.25, 1.0),
            Vec3::Y,
        )
        .with_kind(5);
        assert_eq!(p.position(), Vec3::new(1.0, -2.0, 3.5));
        assert_eq!(p.kind(), 5);
        assert!((p.power() - Vec3::new(0.5, 0.25, 1.0)).abs().max_element() < 1.0 / 128.0);
        assert!(p.incoming().angle_between(Vec3::Y) < 0.8f32.to_radians());
        let mut q = p;
        q.set_axis(2);
        assert_eq!(q.axis(), 2);
        assert_eq!(q.kind(), 5);
        assert_eq!(p.to_le().from_le(), p);
    }

    #[test]
    fn on_disk_byte_layout_is_little_endian() {
        let p = Photon {
            position: [1.0, 0.0, 0.0],
            energy: [1, 2, 3, 4],
            theta: 5,
            phi: 6,
            flags: 0x0102,
        };
        let le = p.to_le();
        let bytes: &[u8] = bytemuck::bytes_of(&le);
        assert_eq!(&bytes[0..4], &1.0f32.to_le_bytes());
        assert_eq!(&bytes[12..18], &[1, 2, 3, 4, 5, 6]);
        assert_eq!(&bytes[18..20], &[0x02, 0x01]);
    }
}
