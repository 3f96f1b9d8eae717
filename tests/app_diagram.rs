//! The diagrams of `cesta diagram` (each chapter's `diagram.rs`): what they draw is exact for a seed
//! (insta snapshots of the primitives, coordinates rounded), every kind draws a labelled figure
//! for every reference scene and the pool, and bad requests get clear errors.

mod common;
use cesta::chapters::DIAGRAMS;
use cesta::diagram::{DiagramOptions, Drawing, View};
use cesta::render::Settings;
use common::*;
use glam::UVec2;

fn options(settings: Settings) -> DiagramOptions {
    DiagramOptions { settings, ..DiagramOptions::default() }
}

/// The diagram of kind `kind`.
fn diagram(scene: &cesta::scene::Scene, kind: &str, o: &DiagramOptions) -> Result<Drawing, String> {
    cesta::chapters::find_diagram(kind).ok_or_else(|| format!("no kind {kind}"))?.diagram(scene, o)
}

/// Small, fixed-seed versions of every kind on the default box: a change in the sampling code (or
/// in what a diagram draws) shows up as a reviewed diff.
#[test]
fn every_kind_draws_the_same_primitives_for_a_seed() {
    let scene = shipped("cornell-box.toml", Some((48, 48)));
    let settings = Settings { seed: 7, max_length: 6, ..Settings::default() };
    for kind in DIAGRAMS.iter().map(|d| d.kind) {
        let mut o = options(settings.clone());
        o.photons = Some(match kind {
            "photons" => 30,
            "kdtree" => 24,
            "knn" => 3000,
            _ => 2000,
        });
        o.options.set("k", 12);
        if kind == "paths" {
            o.algo = Some("bdpt".into());
            o.pixel = Some(UVec2::new(20, 38));
        }
        let d = diagram(&scene, kind, &o).unwrap_or_else(|e| panic!("{kind}: {e}"));
        insta::assert_snapshot!(format!("diagram-{kind}"), d.snapshot());
    }
    // Light tracing: three light paths and their camera connections.
    let mut o = options(settings);
    o.algo = Some("lt".into());
    o.paths = Some(3);
    insta::assert_snapshot!("diagram-paths-lt", diagram(&scene, "paths", &o).unwrap().snapshot());
}

/// Whether an area of the figure holds ink (anything not white).
fn inked(plot: &cesta::app::plot::Plot, x0: u32, y0: u32, x1: u32, y1: u32) -> usize {
    let w = plot.pixmap.width();
    let px = plot.pixmap.pixels();
    let mut n = 0;
    for y in y0..y1.min(plot.pixmap.height()) {
        for x in x0..x1.min(w) {
            let c = px[(y * w + x) as usize];
            if c.red() < 200 || c.green() < 200 || c.blue() < 200 {
                n += 1;
            }
        }
    }
    n
}

/// Every kind renders a non-empty, labelled PNG (a title, captions, a legend) for the reference
/// scenes and the pool.
#[test]
fn every_kind_draws_a_labelled_figure_for_every_shipped_scene() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-diagrams-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in SHIPPED_SCENES {
        let scene = shipped(name, Some((96, 96)));
        for kind in DIAGRAMS.iter().map(|d| d.kind) {
            let mut o = options(Settings { seed: 1, max_length: 8, ..Settings::default() });
            o.photons = Some(if kind == "kdtree" { 60 } else { 4000 });
            let d = diagram(&scene, kind, &o).unwrap_or_else(|e| panic!("{name}, {kind}: {e}"));
            assert!(!d.panels.is_empty() && d.panels.iter().any(|p| !p.items.is_empty()), "{name}, {kind}: nothing drawn");
            assert!(!d.title.is_empty() && !d.legend.is_empty(), "{name}, {kind}: no title or legend");
            let plot = cesta::app::draw::render(&d, 240).expect("a figure");
            let (w, h) = (plot.pixmap.width(), plot.pixmap.height());
            assert!(inked(&plot, 0, 0, w, 30) > 50, "{name}, {kind}: no title drawn");
            assert!(inked(&plot, 0, h - 30, w, h) > 50, "{name}, {kind}: no legend drawn");
            assert!(inked(&plot, 0, 60, w, h - 60) > 500, "{name}, {kind}: empty panels");
            let path = dir.join(format!("{name}-{kind}.png"));
            plot.save(&path).unwrap();
            let back = image::open(&path).unwrap_or_else(|e| panic!("{name}, {kind}: the PNG does not load: {e}"));
            assert_eq!((back.width(), back.height()), (w, h));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The views follow the scene's vertical: in the pool (camera looking down), `side` and `front`
/// draw the water surface as a line across the basin, `top` as the camera sees it.
#[test]
fn views_keep_the_scene_vertical() {
    let scene = shipped("pool-caustic.toml", Some((32, 32)));
    let up = |v| cesta::diagram::Projection::new(&scene, v).axis(1);
    assert_eq!(up(View::Front), 2);
    assert_eq!(up(View::Side), 2);
    assert_eq!(cesta::diagram::Projection::new(&scene, View::Top).axis(2), 2);
    let cornell = shipped("cornell-box.toml", Some((32, 32)));
    let p = cesta::diagram::Projection::new(&cornell, View::Side);
    // Side view of the box: the camera (at y = −4) on the left of the box, z up.
    assert!(p.project(cornell.camera.position).x < p.project(cornell.bound_centre).x);
    assert_eq!(p.axis(1), 2);
}

#[test]
fn bad_requests_get_clear_errors() {
    let scene = shipped("cornell-box.toml", Some((32, 32)));
    assert!(cesta::chapters::find_diagram("paths3").is_none());
    let mut o = options(Settings::default());
    o.pixel = Some(UVec2::new(32, 0));
    assert!(diagram(&scene, "paths", &o).unwrap_err().contains("outside the 32×32 image"));
    o.pixel = None;
    o.algo = Some("ppm".into());
    assert!(diagram(&scene, "paths", &o).unwrap_err().contains("pt, lt, bdpt, bpm or vcm"));
    // The command line: a bad kind exits with the bad-input code and lists the kinds.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cesta"))
        .args(["diagram", "scenes/cornell-box.toml", "--kind", "tree", "--out", "/dev/null"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("valid kinds are paths, techniques, photons, kdtree, knn, ppm, vcm"));
}
