//! The `kdtree` diagram of chapter 5 (`cesta diagram SCENE --kind kdtree`): the splitting planes
//! of a kd-tree over the photons on one surface, level by level.
//!
//! ```text
//! cargo run --release -- diagram scenes/cornell-box.toml --kind kdtree --out kdtree.png
//! ```

use crate::chapters::kdtree::KdTree;
use crate::chapters::photon_diagram::photon_settings;
use crate::chapters::photons::{trace_map, MapKind, Photon};
use crate::diagram::{default_pixel, surface_seen, surface_view, DiagramEntry, DiagramOptions, Drawing, Ink, Item, Key, Mark, Panel, Projection};
use crate::scene::{Intersection, Scene};
use glam::Vec2;

pub const DIAGRAM: DiagramEntry = DiagramEntry {
    kind: "kdtree",
    chapter: "05-kd-tree",
    summary: "the splitting planes of a kd-tree over the photons on one surface, level by level",
    draw: kdtree,
};

/// The photons stored on the plane of `hit` (its surface, within a small distance).
fn on_surface(scene: &Scene, photons: &[Photon], hit: &Intersection) -> Vec<Photon> {
    let eps = 1e-3 * scene.bound_radius;
    photons.iter().filter(|p| (p.position() - hit.p).dot(hit.ng).abs() < eps).copied().collect()
}

/// Draws the `kdtree` diagram.
///
/// # Errors
/// A pixel that sees no surface with photons on it.
pub fn kdtree(scene: &Scene, o: &DiagramOptions) -> Result<Drawing, String> {
    let p = o.pixel.unwrap_or_else(|| default_pixel(scene));
    let hit = surface_seen(scene, p, p)?;
    // Trace until the surface holds the photons asked for, doubling the photons traced (at most
    // 12 times).
    let want = o.photons.unwrap_or(150) as usize;
    let mut total = want as u64 * 4;
    let mut mine = Vec::new();
    for _ in 0..12 {
        let map = trace_map(scene, &photon_settings(o, total), MapKind::Global, total);
        mine = on_surface(scene, &map.photons, &hit);
        if mine.len() >= want {
            break;
        }
        total *= 2;
    }
    mine.truncate(want);
    if mine.len() < 2 {
        return Err(format!("too few photons land on the surface seen by pixel {},{}", p.x, p.y));
    }
    let tree = KdTree::build(mine);
    let proj = surface_view(scene, o, &hit);
    let mut d = Drawing::new(scene, &proj, format!("a kd-tree over the {} photons on the surface seen by pixel {},{}", tree.len(), p.x, p.y), false);
    let nodes = tree.photons();
    let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for ph in nodes {
        let q = proj.project(ph.position());
        lo = lo.min(q);
        hi = hi.max(q);
    }
    let pad = (hi - lo).max_element() * 0.02;
    let (lo, hi) = (lo - pad, hi + pad);
    let depth_of = |i: usize| (usize::BITS - 1 - i.leading_zeros()) as u8;
    let levels = depth_of(nodes.len()) + 1;
    for show in [1u8, 2, 4, levels] {
        let mut items = Vec::new();
        split_lines(&proj, nodes, 1, (lo, hi), show, &mut items);
        for ph in nodes {
            items.push(Item::Mark { at: proj.project(ph.position()), mark: Mark::Dot, ink: Ink::Text });
        }
        let caption = if show >= levels { format!("all {levels} levels") } else { format!("the first {show} level{}", if show == 1 { "" } else { "s" }) };
        d.panels.push(Panel { caption, items });
    }
    d.bounds = (lo, hi);
    d.legend = (0..levels.min(6)).map(|l| (Key::Line(Ink::Level(l), false), format!("split at depth {l}{}", if l == 5 { " and deeper" } else { "" }))).collect();
    Ok(d)
}

/// The splitting line of node `i` across its region, and its children's, down to depth `show`.
fn split_lines(proj: &Projection, nodes: &[Photon], i: usize, region: (Vec2, Vec2), show: u8, items: &mut Vec<Item>) {
    let depth = (usize::BITS - 1 - i.leading_zeros()) as u8;
    if i > nodes.len() || depth >= show {
        return;
    }
    let p = &nodes[i - 1];
    let axis = p.axis as usize;
    if axis >= 3 || 2 * i > nodes.len() {
        return; // a leaf
    }
    // Which drawing axis the world axis is (the tree splits only in-plane for a flat surface).
    let Some(k) = (0..2).find(|&k| proj.axis(k) == axis) else {
        return;
    };
    let c = proj.project(p.position())[k];
    let (lo, hi) = region;
    let (a, b) = if k == 0 { (Vec2::new(c, lo.y), Vec2::new(c, hi.y)) } else { (Vec2::new(lo.x, c), Vec2::new(hi.x, c)) };
    items.push(Item::Line { points: vec![a, b], ink: Ink::Level(depth.min(5)), dashed: false, width: (3.5 - 0.5 * f32::from(depth)).max(1.0) });
    let mut left_hi = hi;
    let mut right_lo = lo;
    left_hi[k] = c;
    right_lo[k] = c;
    // The left child holds the photons below the split in world coordinates: on the drawing's
    // smaller side unless the view flips that axis.
    let (first, second) = if proj.sign(k) < 0.0 { ((right_lo, hi), (lo, left_hi)) } else { ((lo, left_hi), (right_lo, hi)) };
    split_lines(proj, nodes, 2 * i, first, show, items);
    split_lines(proj, nodes, 2 * i + 1, second, show, items);
}

