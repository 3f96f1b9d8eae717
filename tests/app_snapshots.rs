//! insta snapshots of what is deterministic: scene summaries (`cesta info`) and the statistics of
//! small fixed-seed renders. A change in sampling code shows up here as a diff to review.

mod common;
use common::*;
use std::path::Path;

#[test]
fn scene_summaries() {
    for name in SHIPPED_SCENES {
        let scene = shipped(name, None);
        let text = cesta::app::cli::info_text(Path::new(name), &scene);
        insta::assert_snapshot!(format!("info-{name}"), text);
    }
}

#[test]
fn small_render_statistics() {
    let mut out = String::new();
    for name in ["cornell-box.toml", "cornell-small-spheres-point.toml"] {
        let scene = shipped(name, Some((32, 32)));
        for algo in ["pt", "lt", "bdpt"] {
            let img = render(&scene, algo, 4, 2024, 10, 0);
            let m = img.mean();
            let max = img.pixels.iter().fold(0.0f32, |a, p| a.max(p.max_element()));
            let black = img.pixels.iter().filter(|p| p.max_element() == 0.0).count();
            out += &format!("{name} {algo}: mean {:.5} {:.5} {:.5}, max {:.4}, black pixels {black}\n", m.x, m.y, m.z, max);
        }
    }
    insta::assert_snapshot!("render-statistics", out);
}
