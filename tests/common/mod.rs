//! Helpers for the end-to-end tests: the workspace's binaries (see the test-kit crate).
#![allow(unused_imports)]

pub use test_kit::bins::{Tool, bin, root, stderr};
