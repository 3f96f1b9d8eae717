//! # Chapter 10 — vertex connection and merging (`--algo vcm`)
//!
//! What it adds: photon mapping as one more bidirectional technique (Georgiev, Křivánek, Davidovič &
//! Slusallek 2012; Hachisuka, Pantaleoni & Jensen 2012 found the same independently). BDPT joins a
//! light vertex and a camera vertex with a segment; *vertex merging* joins them when they merely lie
//! within a radius r of each other on a surface — exactly what a photon-map query does. Seen as a
//! sampling technique for the full path, a merge has density ≈ π r² · (the density of the light
//! vertex), so it can be weighted against the connections by MIS like any other technique, and the
//! recursive sums of chapter 3 need only the third quantity, `d_vm`, they already carry
//! (tech. rep. §4–5; merging weight constant η_VCM = π r² N_light, tech. rep. (20)).
//!
//! The step from chapter 9 is small: its iteration, with chapter 3's connections added back
//! (tech. rep. §2):
//! 1. trace one light subpath per pixel with chapter 3's `light_subpath`, which also splats its
//!    t = 1 techniques, and keep all their non-specular vertices (chapter 9's [`LightVertices`]);
//! 2. search them with chapter 5's hash grid (or with `--kd-tree` its kd-tree; the grid is 1.06–1.33×
//!    faster on the reference scenes: `cargo bench --bench reference -- vcm vcm-kd`) for this
//!    iteration's radius r_i (chapter 9's [`merge_radius2`]);
//! 3. trace one camera subpath per pixel with chapter 3's `camera_subpath`: every technique of BDPT
//!    with this pixel's light subpath, and, through its `extra` hook, chapter 9's merge at each
//!    non-specular vertex ([`LightVertices::merge`], tech. rep. (37)–(39)).
//!
//! What changes in the MIS is one constant: with both kinds of technique on, a connection's
//! denominator includes the merges (`vm_weight` = Mis(η_VCM)) and a merge's includes the
//! connections (`vc_weight` = Mis(1/η_VCM)), η_VCM = π r² N_light (tech. rep. (20)).
//!
//! The quizzes: the glass sphere of `cornell-large-glass-point.toml` keeps both its camera-side
//! image and its caustic; the pool floor of `pool-caustic.toml` gets its caustic (L S D S E, which
//! only merging can sample) — the step beyond chapter 3.
//!
//! Reductions (both tested image for image): with merging off (`--no-merging`) the estimator is
//! BDPT's; with connections off (`--no-connections`) it is chapter 9's `bpm`.
//!
//! Run it:
//! ```text
//! cargo run --release -- render scenes/pool-caustic.toml --algo vcm --spp 64 --out pool-vcm.png
//! cargo run --release -- render scenes/cornell-large-glass-point.toml --algo vcm --spp 64 --out quiz1-vcm.png
//! ```

use crate::bsdf::Bsdf;
use crate::chapters::bdpt::{Bdpt, MisContext, SubpathMis};
use crate::chapters::bpm::{merge_radius2, LightVertices};
use crate::film::Frame;
use crate::render::{for_each_pixel_splatting, Algorithm, AlgorithmEntry, Settings};
use crate::scene::{Intersection, Scene};
use std::f32::consts::PI;

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "vcm",
    chapter: "10-vcm",
    summary: "vertex connection and merging: BDPT plus photon-map merging, all by MIS",
    new: |scene, settings| {
        let o = &settings.photons;
        let mut bdpt = Bdpt::new(scene);
        bdpt.connections = o.connections;
        // Without specular surfaces there are no S D S paths and BDPT's connections sample every
        // path: merging would only cost time (`cesta info` says so; `--explain` prints it).
        let merge = o.merging && (scene.info.specular || !o.connections);
        Box::new(Vcm { bdpt, merge, kd_tree: o.kd_tree, skipped_merging: o.merging && !merge })
    },
};

pub struct Vcm {
    /// Chapter 3's subpaths and connections (`bdpt.connections` off: chapter 9's estimator).
    pub bdpt: Bdpt,
    /// Vertex merging on (off: the estimator is BDPT's).
    pub merge: bool,
    /// Search the light vertices with the kd-tree instead of the hash grid.
    pub kd_tree: bool,
    /// Merging was asked for but skipped: the scene has no specular surfaces.
    pub skipped_merging: bool,
}

impl Algorithm for Vcm {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let pixels = u64::from(frame.width * frame.height);
        let n_light = pixels as f32;
        // This iteration's radius and MIS constants (tech. rep. (20)).
        let r2 = merge_radius2(scene, settings, iteration);
        let eta = PI * r2 * n_light;
        let h = settings.heuristic;
        let on = |yes: bool, x: f32| if yes { h.mis(x) } else { 0.0 };
        let ctx = MisContext {
            heuristic: h,
            light_paths: n_light,
            vm_weight: on(self.merge, eta),
            vc_weight: on(self.merge && self.bdpt.connections, 1.0 / eta),
        };

        // 1–2. Light subpaths, one per pixel, with their t = 1 splats; their vertices searchable.
        let keep = self.bdpt.connections;
        let lights = LightVertices::trace(settings, iteration, pixels, frame, r2, (keep, self.merge, self.kd_tree), |rng, v, splats| {
            self.bdpt.light_subpath(scene, settings, &ctx, rng, v, splats);
        });

        // 3. Camera subpaths: BDPT's techniques with this pixel's light subpath, plus merges.
        let max = settings.max_length;
        for_each_pixel_splatting(settings, iteration, frame, || (), |px, rng, _, _| {
            let own = lights.path((px.y * scene.camera.width + px.x) as usize);
            let raster = px.as_vec2() + rng.uniform2();
            let mut merge = |hit: &Intersection, bsdf: &Bsdf, mis: &SubpathMis, j, q, beta| lights.merge(&ctx, hit, bsdf, mis, j, q, beta, max);
            self.bdpt.camera_subpath(scene, settings, &ctx, raster, rng, own, &mut merge)
        });
    }

    fn notes(&self) -> Vec<String> {
        let mut notes = self.bdpt.notes();
        if self.merge {
            notes.push("merging radius shrinks per iteration (Knaus & Zwicker); consistent, not unbiased".into());
        }
        if self.skipped_merging {
            notes.push("skipped vertex merging: no specular surfaces, so no S D S paths, and BDPT's connections sample every path (the estimator is BDPT's)".into());
        }
        notes
    }
}
