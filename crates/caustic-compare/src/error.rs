//! What can go wrong, each with the one line the user reads.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("{path}: not a readable OpenEXR file ({message})")]
    Read { path: PathBuf, message: String },
    #[error("{path}: no layer {layer:?} (channels: {available})")]
    MissingLayer {
        path: PathBuf,
        layer: String,
        available: String,
    },
    #[error("{path}: parts of different sizes ({a} and {b})")]
    PartSizes { path: PathBuf, a: String, b: String },
    #[error(
        "sizes differ: {render} is {rw}x{rh}, {reference} is {w}x{h} (render at the reference's resolution)"
    )]
    SizeMismatch {
        render: String,
        rw: usize,
        rh: usize,
        reference: String,
        w: usize,
        h: usize,
    },
    #[error("{what}: {count} non-finite values in the reference, the first at pixel ({x}, {y})")]
    NonFiniteReference {
        what: String,
        count: usize,
        x: usize,
        y: usize,
    },
    #[error(
        "{path}: no receiver.Y channel for the default mask (render it with this caustic-render, or pass --mask all)"
    )]
    NoReceiverMask { path: PathBuf },
    #[error("no pixel to compare: the mask is empty")]
    EmptyMask,
    #[error("the reference's mean over the mask is {mean}: a relative error needs a positive one")]
    ZeroReference { mean: f64 },
    #[error("{path}: {message}")]
    Scene { path: PathBuf, message: String },
    #[error("{path}: cannot write: {message}")]
    Write { path: PathBuf, message: String },
}
