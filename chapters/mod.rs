//! The course's stages, one folder a chapter. This list is the only place a stage is registered: a
//! new chapter adds its folder and lines here — in `chapters!` if it is an algorithm (it defines
//! `ENTRY`), in `diagrams!` if it draws a diagram kind (its `diagram.rs` defines `DIAGRAM`), as a
//! plain module if it is a stage that later algorithms build on.

use crate::diagram::DiagramEntry;
use crate::options::OptionSpec;
use crate::render::AlgorithmEntry;

macro_rules! chapters {
    ($($file:literal => $module:ident),* $(,)?) => {
        $( #[path = $file] pub mod $module; )*
        /// Every algorithm `--algo` accepts, in chapter order.
        pub const ALGORITHMS: &[AlgorithmEntry] = &[$($module::ENTRY),*];
    };
}

macro_rules! diagrams {
    ($($file:literal => $module:ident),* $(,)?) => {
        $( #[path = $file] pub mod $module; )*
        /// Every diagram kind `--kind` accepts, in chapter order.
        pub const DIAGRAMS: &[DiagramEntry] = &[$($module::DIAGRAM),*];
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

diagrams! {
    "01-path-tracing/diagram.rs" => path_diagram,
    "03-bdpt/diagram.rs" => technique_diagram,
    "04-photon-emission/diagram.rs" => photon_diagram,
    "05-kd-tree/diagram.rs" => kdtree_diagram,
    "06-radiance-estimate/diagram.rs" => knn_diagram,
    "08-progressive-photon-mapping/diagram.rs" => ppm_diagram,
    "10-vcm/diagram.rs" => vcm_diagram,
}

// Stages the algorithms build on, and the code beside a chapter's main file.
#[path = "03-bdpt/subpath.rs"]
pub mod subpath;
#[path = "03-bdpt/techniques.rs"]
pub mod techniques;
#[path = "04-photon-emission/photons.rs"]
pub mod photons;
#[path = "04-photon-emission/record.rs"]
pub mod photon_record;
#[path = "05-kd-tree/kdtree.rs"]
pub mod kdtree;
#[path = "09-robust-photon-mapping/light_vertices.rs"]
pub mod light_vertices;

/// The algorithm called `name`.
#[must_use]
pub fn find(name: &str) -> Option<&'static AlgorithmEntry> {
    ALGORITHMS.iter().find(|a| a.name == name)
}

/// The diagram kind called `kind`.
#[must_use]
pub fn find_diagram(kind: &str) -> Option<&'static DiagramEntry> {
    DIAGRAMS.iter().find(|d| d.kind == kind)
}

/// Every option any algorithm declares, each name once (the first declaration), in chapter order,
/// with the algorithms that read it.
#[must_use]
pub fn all_options() -> Vec<(&'static OptionSpec, Vec<&'static str>)> {
    let mut out: Vec<(&'static OptionSpec, Vec<&'static str>)> = Vec::new();
    for a in ALGORITHMS {
        for &spec in a.options {
            match out.iter_mut().find(|(s, _)| s.name == spec.name) {
                Some((_, users)) => users.push(a.name),
                None => out.push((spec, vec![a.name])),
            }
        }
    }
    out
}
