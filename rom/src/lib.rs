//! `hoogoven-rom`: surrogate (reduced-order) models of the burden.
//!
//! Owns: the `no_std`, allocation-free evaluator of fitted models (always
//! built); behind feature `std`, model files from/to paths and JSON
//! summaries; behind feature `fit`, datasets, POD bases and the constrained
//! least-squares fit; behind feature `capi`, the C ABI.
//! Must not: allocate or use `std` in the evaluator (proven by `nostd-check/`),
//! or use `unsafe` outside the C-ABI module.
#![no_std]
#![cfg_attr(not(feature = "capi"), forbid(unsafe_code))]
#![cfg_attr(feature = "capi", deny(unsafe_code))]

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "capi")]
pub mod capi;
#[cfg(feature = "fit")]
pub mod dataset;
pub mod file;
#[cfg(feature = "fit")]
pub mod fit;
#[cfg(feature = "std")]
pub mod json;
pub mod model;
#[cfg(feature = "fit")]
mod qp;
#[cfg(feature = "serve")]
pub mod serve;
pub mod terms;

pub use file::{FileError, FileProblem};
pub use model::{Answer, Model, QueryError};
