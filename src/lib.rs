//! # ember
//!
//! A physically based Monte Carlo renderer. Ray traversal is done by Intel
//! Embree (through a small C shim, `accel::embree`) or by a built-in pure-Rust
//! BVH (`accel::bvh`) behind one interface, [`accel::Accel`]; everything Monte
//! Carlo — samplers, warps, estimators, BxDFs, lights, integrators, film — is
//! Rust.
//!
//! See `ARCHITECTURE.md` for the data flow and the decisions behind it.

pub mod accel;
pub mod analysis;
pub mod bench;
pub mod bxdf;
pub mod cli;
pub mod color;
pub mod error;
pub mod film;
pub mod geometry;
pub mod integrator;
pub mod lanes;
pub mod light;
pub mod render;
pub mod sampler;
pub mod sampling;
pub mod scene;
pub mod stats;

pub use error::Error;
