//! The course's exercises: one function at the heart of a stage per file, which the student
//! writes. Every file starts as a stub (`todo!`) with the function's signature and a doc comment
//! saying what to compute and which formula of the lecture it implements; `cesta hint ID` gives
//! hints one at a time, `cesta grade ID` checks the function, `cesta exercises` lists them all.
//!
//! The renderer uses the student's function wherever the chapter uses its own once the exercise is
//! switched on (`cesta render … --student ID`, or `--student all`): the chapter's function asks
//! [`on`] first. Off (the default), every chapter runs its own code and the images keep their bits.
//! `cesta exercises export DIR` writes a hand-out in which the chapters' own code of every
//! exercise is replaced by a call to the student's function.

use std::sync::atomic::{AtomicBool, Ordering};

pub mod ch01_light_pdf;
pub mod ch01_mis_weight;
pub mod ch02_camera_importance;
pub mod ch02_splat;
pub mod ch03_connection;
pub mod ch03_mis_scatter;
pub mod ch04_choose_light;
pub mod ch04_roulette;
pub mod ch05_heap_push;
pub mod ch05_left_subtree;
pub mod ch06_cone_filter;
pub mod ch06_radiance_estimate;
pub mod ch07_final_gather;
pub mod ch07_precomputed;
pub mod ch08_ppm_update;
pub mod ch08_radius_schedule;
pub mod ch09_merge_contribution;
pub mod ch09_merge_weight;
pub mod ch10_connection_weight;
pub mod ch10_mis_constants;

/// The exercises, in course order: the index of each is its switch.
pub const IDS: [&str; 20] = [
    "ch01-mis-weight",
    "ch01-light-pdf",
    "ch02-camera-importance",
    "ch02-splat",
    "ch03-connection",
    "ch03-mis-scatter",
    "ch04-choose-light",
    "ch04-roulette",
    "ch05-left-subtree",
    "ch05-heap-push",
    "ch06-radiance-estimate",
    "ch06-cone-filter",
    "ch07-final-gather",
    "ch07-precomputed",
    "ch08-ppm-update",
    "ch08-radius-schedule",
    "ch09-merge-weight",
    "ch09-merge-contribution",
    "ch10-mis-constants",
    "ch10-connection-weight",
];

/// The switch of each exercise, by its place in [`IDS`].
pub mod id {
    pub const CH01_MIS_WEIGHT: usize = 0;
    pub const CH01_LIGHT_PDF: usize = 1;
    pub const CH02_CAMERA_IMPORTANCE: usize = 2;
    pub const CH02_SPLAT: usize = 3;
    pub const CH03_CONNECTION: usize = 4;
    pub const CH03_MIS_SCATTER: usize = 5;
    pub const CH04_CHOOSE_LIGHT: usize = 6;
    pub const CH04_ROULETTE: usize = 7;
    pub const CH05_LEFT_SUBTREE: usize = 8;
    pub const CH05_HEAP_PUSH: usize = 9;
    pub const CH06_RADIANCE_ESTIMATE: usize = 10;
    pub const CH06_CONE_FILTER: usize = 11;
    pub const CH07_FINAL_GATHER: usize = 12;
    pub const CH07_PRECOMPUTED: usize = 13;
    pub const CH08_PPM_UPDATE: usize = 14;
    pub const CH08_RADIUS_SCHEDULE: usize = 15;
    pub const CH09_MERGE_WEIGHT: usize = 16;
    pub const CH09_MERGE_CONTRIBUTION: usize = 17;
    pub const CH10_MIS_CONSTANTS: usize = 18;
    pub const CH10_CONNECTION_WEIGHT: usize = 19;
}

static ON: [AtomicBool; IDS.len()] = [const { AtomicBool::new(false) }; IDS.len()];

/// Whether the renderer uses the student's function of exercise `i` (an [`id`]).
#[must_use]
#[inline(always)]
pub fn on(i: usize) -> bool {
    ON[i].load(Ordering::Relaxed)
}

/// Switches exercise `i` on or off for the rest of the run.
pub fn switch(i: usize, on: bool) {
    ON[i].store(on, Ordering::Relaxed);
}

/// The place of exercise `name` in [`IDS`].
#[must_use]
pub fn index(name: &str) -> Option<usize> {
    IDS.iter().position(|n| *n == name)
}
