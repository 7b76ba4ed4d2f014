//! The photon map of Jensen's "Rendering Caustics on Non-Lambertian Surfaces" (GI 1996).
//!
//! - [`Photon`]: exactly 20 bytes (position, RGBE power, quantised incoming direction, flags).
//! - [`StreamWriter`] / [`StreamReader`]: the chunked photon stream a tracer writes to a pipe.
//! - [`balance()`]: the paper's left-balanced kd-tree, built in place in heap order;
//!   [`balance_bucketed`]: the same median splits in in-order layout with leaf buckets (the
//!   faster default of `photon-balance`, still 20 bytes per photon and no pointers);
//!   [`build_unbalanced`]: the arrival-order tree of the paper's comparison. Both balanced
//!   layouts use every core of rayon's pool and give the serial algorithm's bytes;
//!   [`advise_huge_pages`] on the array before filling it speeds up the heap permutation.
//! - [`PhotonMap`]: a map file opened memory-mapped and zero-copy (or built in memory),
//!   searched by [`PhotonMap::locate`] for the N nearest photons into a caller-owned
//!   [`NearestPhotons`], whatever its [`TreeLayout`].
//!
//! Power normalisation: a stored power is what the photon carries if its run had emitted
//! one photon in total; multiply decoded powers by [`PhotonMap::power_scale`]
//! (1 / photons emitted), so merged shards and runs normalise with no rescaling.
//!
//! ```
//! use glam::Vec3;
//! use photon_map::{NearestPhotons, Photon, PhotonMap};
//! let photons: Vec<Photon> = (0..100)
//!     .map(|i| Photon::new(Vec3::new(i as f32 * 0.01, 0.0, 0.0), Vec3::ONE, Vec3::Y))
//!     .collect();
//! let map = PhotonMap::balanced_in_memory(photons, 100);
//! let mut nearest = NearestPhotons::new(10);
//! map.locate(Vec3::new(0.5, 0.0, 0.0), 1.0, &mut nearest);
//! assert_eq!(nearest.len(), 10);
//! assert!(nearest.max_dist2() <= 0.05 * 0.05 + 1e-6);
//! ```

mod balance;
mod build;
mod direction;
mod error;
mod format;
mod huge_pages;
mod map;
mod median;
mod merge;
mod nearest;
mod photon;
mod presorted;
mod rgbe;
mod unbalanced;
mod within;

pub use balance::{balance, balance_bucketed, heap_to_inorder, left_subtree_size};
pub use build::{Input, MapBuild, build_map};
pub use direction::{decode_direction, encode_direction};
pub use error::MapError;
pub use format::{
    Contents, DEFAULT_BUCKET, FORMAT_VERSION, Header, MAGIC, MAX_CHUNK_RECORDS, StreamInfo,
    StreamReader, StreamWriter, Trailer, TreeLayout, read_stream, write_map,
};
pub use huge_pages::advise_huge_pages;
pub use map::PhotonMap;
pub use merge::merge_headers;
pub use nearest::{NearestPhotons, brute_force, dist2, prefetch};
pub use photon::{AXIS_LEAF, AXIS_MASK, Photon};
pub use rgbe::{decode_rgbe, encode_rgbe, encode_rgbe_dithered};
pub use unbalanced::build_unbalanced;
pub use within::RangeSearch;
