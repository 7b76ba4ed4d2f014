//! caustic-compare: the error of a rendered EXR layer (by default `caustic`) against a
//! reference, either another EXR (a converged render) or the closed form of the mirror scenes,
//! over a mask (by default the pixels whose eye rays first hit a caustic receiver: the
//! `receiver.Y` channel caustic-render writes, so no scene is needed).
//!
//! - [`compare`]: the metric (`rel_rmse` = sqrt(mean((L - L_ref)^2)) / mean(L_ref), `bias`,
//!   the per-pixel relative RMS, the largest error), the same wherever an error is reported;
//! - [`closed_form`]: the mirror scene's exact caustic and its analytic photons;
//! - [`exr_file`]: channels and layers of EXR files; [`diff`]: the false-colour error image;
//! - [`files`]: a comparison of files, as the binary and the study make it.
//!
//! ```no_run
//! use caustic_compare::files::{Reference, Request, compare_files};
//! let req = Request::new("out/ring.exr".into(), Reference::Exr("references/ring.exr".into()));
//! let (report, _) = compare_files(&req).unwrap();
//! println!("{}", report.line());
//! ```

mod atomic;
pub mod closed_form;
pub mod compare;
pub mod diff;
mod error;
pub mod exr_file;
pub mod files;

pub use atomic::write_atomically;
pub use compare::{Comparison, channel_mean};
pub use error::CompareError;
pub use files::{MaskChoice, Reference, Request, compare_files};
