//! cesta — a courseware renderer that teaches light transport step by step.
//!
//! Three layers, each using only the ones below it:
//! - `src/`: the engine every chapter shares (scene, ray casting, BSDFs, lights, camera, film, the
//!   deterministic parallel render loop, the recorder, the diagram model, the hash grid). It knows
//!   no chapter: no module here names one, and `tests/engine_layout.rs` checks it.
//! - `chapters/`: one stage per chapter, compiled into this crate ([`chapters`]), and the
//!   student's side of the exercises carved from them ([`exercises`], `exercises/`).
//! - `app/`: the application above both ([`app`]): the command line, `bench`, `stress`, plots,
//!   figures and the drawing of diagrams.

// `!(x > 0.0)` is used on purpose throughout: unlike `x <= 0.0` it is also true for NaN, which is
// how bad values are caught at the boundaries (scene input, sampled densities, projections).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bsdf;
pub mod bvh;
pub mod camera;
pub mod diagram;
pub mod film;
pub mod geometry;
pub mod hashgrid;
pub mod light;
pub mod load;
pub mod math;
pub mod options;
pub mod record;
pub mod render;
pub mod rng;
pub mod sampling;
pub mod scene;

#[path = "../chapters/mod.rs"]
pub mod chapters;

#[path = "../exercises/mod.rs"]
pub mod exercises;

#[path = "../app/mod.rs"]
pub mod app;
