//! The course's stages, one file a chapter. This list is the only place an algorithm is registered:
//! a new chapter adds its folder and one line here — in `chapters!` if it is an algorithm (it
//! defines `ENTRY`), as a plain module if it is a stage that later algorithms build on.

use crate::render::AlgorithmEntry;

macro_rules! chapters {
    ($($file:literal => $module:ident),* $(,)?) => {
        $( #[path = $file] pub mod $module; )*
        /// Every algorithm `--algo` accepts, in chapter order.
        pub const ALGORITHMS: &[AlgorithmEntry] = &[$($module::ENTRY),*];
    };
}

chapters! {
    "01-path-tracing/pt.rs" => pt,
    "02-light-tracing/lt.rs" => lt,
    "03-bdpt/bdpt.rs" => bdpt,
    "06-radiance-estimate/estimate.rs" => estimate,
    "07-final-gathering/pm.rs" => pm,
    "08-progressive-photon-mapping/ppm.rs" => ppm,
    "09-robust-photon-mapping/bpm.rs" => bpm,
    "10-vcm/vcm.rs" => vcm,
}

#[path = "04-photon-emission/photons.rs"]
pub mod photons;
#[path = "05-kd-tree/kdtree.rs"]
pub mod kdtree;
#[path = "03-bdpt/techniques.rs"]
pub mod techniques;
pub mod diagrams;

/// The algorithm called `name`.
#[must_use]
pub fn find(name: &str) -> Option<&'static AlgorithmEntry> {
    ALGORITHMS.iter().find(|a| a.name == name)
}
