//! Root package: holds the end-to-end tests under `tests/`.
