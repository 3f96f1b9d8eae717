//! cesta — a courseware renderer that teaches light transport step by step.
//!
//! `src/` is the engine every chapter shares; `chapters/` holds one stage per chapter, compiled into
//! this crate. The engine never depends on a chapter: only the command line reads the algorithm list.

// `!(x > 0.0)` is used on purpose throughout: unlike `x <= 0.0` it is also true for NaN, which is
// how bad values are caught at the boundaries (scene input, sampled densities, projections).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod bsdf;
pub mod bvh;
pub mod camera;
pub mod cli;
pub mod diagram;
pub mod figure;
pub mod film;
pub mod geometry;
pub mod light;
pub mod load;
pub mod math;
pub mod plot;
pub mod record;
pub mod render;
pub mod rng;
pub mod sampling;
pub mod scene;
pub mod stress;

#[path = "../chapters/mod.rs"]
pub mod chapters;
