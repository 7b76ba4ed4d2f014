//! Stiff and extreme cases, each stating the bound it holds (README, "Numerical robustness").
//! Every case asserts that no NaN or Inf reaches a photon or a pixel and that no energy is
//! created, besides its own bound. Run with `cargo test --release --test stiff`.

mod harness;

mod cognac;
mod dielectrics;
mod geometry;
mod glossy;
mod grazing;
mod maps;
mod rgbe_range;
mod scale;
