//! Chapter 5: the kd-tree and the hash grid against brute force, on random sets of every size from
//! 1 to 40 and larger ones, with duplicate points, points on one plane and on one line, and k larger
//! than the set.

use cesta::chapters::kdtree::{left_subtree_size, KdTree};
use cesta::hashgrid::HashGrid;
use cesta::chapters::photons::Photon;
use cesta::rng::Rng;
use glam::Vec3A;

fn photon(p: Vec3A) -> Photon {
    Photon::new(p, Vec3A::Z, Vec3A::ONE, 1)
}

/// Point sets of different shapes.
fn sets(rng: &mut Rng) -> Vec<(String, Vec<Vec3A>)> {
    let mut out = Vec::new();
    let r3 = |rng: &mut Rng| Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform());
    for n in 1..=40 {
        out.push((format!("random {n}"), (0..n).map(|_| r3(rng)).collect()));
    }
    for n in [100, 1000, 4097] {
        out.push((format!("random {n}"), (0..n).map(|_| r3(rng)).collect()));
    }
    out.push(("all the same point".into(), vec![Vec3A::splat(0.25); 37]));
    out.push(("three distinct points".into(), (0..200).map(|i| Vec3A::splat([0.1, 0.5, 0.9][i % 3])).collect()));
    out.push(("one plane".into(), (0..500).map(|_| { let v = r3(rng); Vec3A::new(v.x, v.y, 0.5) }).collect()));
    out.push(("one line".into(), (0..500).map(|_| Vec3A::new(0.3, 0.3, rng.uniform())).collect()));
    out.push(("a grid (many ties)".into(), (0..512).map(|i| Vec3A::new((i % 8) as f32, ((i / 8) % 8) as f32, (i / 64) as f32) * 0.125).collect()));
    out
}

fn brute(points: &[Vec3A], x: Vec3A) -> Vec<f32> {
    let mut d: Vec<f32> = points.iter().map(|p| (*p - x).length_squared()).collect();
    d.sort_by(f32::total_cmp);
    d
}

#[test]
fn left_balanced_sizes() {
    // n = 2^h − 1 is perfectly balanced; otherwise the last level fills from the left.
    for (n, left) in [(1, 0), (2, 1), (3, 1), (4, 2), (5, 3), (6, 3), (7, 3), (8, 4), (12, 7), (15, 7), (16, 8)] {
        assert_eq!(left_subtree_size(n), left, "n = {n}");
    }
}

#[test]
fn tree_invariants_hold() {
    let mut rng = Rng::new(5, 6);
    for (name, pts) in sets(&mut rng) {
        let tree = KdTree::build(pts.iter().map(|p| photon(*p)).collect());
        assert_eq!(tree.len(), pts.len(), "{name}");
        let nodes = tree.photons();
        // Every node's subtrees lie on their side of its plane.
        fn check(nodes: &[Photon], i: usize, axis: usize, plane: f32, left: bool, name: &str) {
            if i > nodes.len() {
                return;
            }
            let v = nodes[i - 1].position[axis];
            assert!(if left { v <= plane } else { v >= plane }, "{name}: node {i}");
            check(nodes, 2 * i, axis, plane, left, name);
            check(nodes, 2 * i + 1, axis, plane, left, name);
        }
        for i in 1..=nodes.len() {
            if 2 * i <= nodes.len() {
                let a = nodes[i - 1].axis as usize;
                assert!(a < 3, "{name}: inner node {i} without an axis");
                check(nodes, 2 * i, a, nodes[i - 1].position[a], true, &name);
                check(nodes, 2 * i + 1, a, nodes[i - 1].position[a], false, &name);
            }
        }
        let mut a: Vec<[u32; 3]> = nodes.iter().map(|p| p.position.map(f32::to_bits)).collect();
        let mut b: Vec<[u32; 3]> = pts.iter().map(|p| p.to_array().map(f32::to_bits)).collect();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "{name}: the tree holds exactly the photons");
    }
}

#[test]
fn nearest_and_within_match_brute_force() {
    let mut rng = Rng::new(7, 8);
    for (name, pts) in sets(&mut rng) {
        let tree = KdTree::build(pts.iter().map(|p| photon(*p)).collect());
        let mut out = Vec::new();
        for q in 0..30 {
            // Queries near the points, far away, and exactly on a point.
            let x = match q % 3 {
                0 => Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()),
                1 => Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * 3.0 - 1.0,
                _ => pts[(rng.uniform() * pts.len() as f32) as usize % pts.len()],
            };
            let all = brute(&pts, x);
            for k in [1usize, 2, 5, 8, 50, pts.len(), pts.len() + 7] {
                for max_r2 in [f32::INFINITY, 0.04, 1e-6] {
                    tree.nearest(x, k, max_r2, &mut out);
                    let mut got: Vec<f32> = out.iter().map(|(d, _)| *d).collect();
                    got.sort_by(f32::total_cmp);
                    let expected: Vec<f32> = all.iter().copied().filter(|d| *d < max_r2).take(k).collect();
                    assert_eq!(got, expected, "{name}: k = {k}, max r² = {max_r2}, x = {x}");
                    for (d, p) in &out {
                        assert_eq!(*d, (p.position() - x).length_squared());
                    }
                }
            }
            // The nearest accepted photon: a third of them, chosen by position.
            let accept = |p: Vec3A| (p.x * 1000.0) as i32 % 3 == 0;
            for max_r2 in [f32::INFINITY, 0.04, 1e-6] {
                let expected = pts.iter().filter(|p| accept(**p)).map(|p| (*p - x).length_squared()).filter(|d| *d < max_r2).min_by(f32::total_cmp);
                let got = tree.nearest_where(x, max_r2, |p| accept(p.position()));
                assert_eq!(got.map(|(d, _)| d), expected, "{name}: nearest accepted, max r² = {max_r2}, x = {x}");
                if let Some((d, p)) = got {
                    assert!(accept(p.position()) && d == (p.position() - x).length_squared(), "{name}: the photon returned is accepted and at its distance");
                }
            }
            for r in [0.01f32, 0.1, 0.3, 2.0] {
                let mut got = Vec::new();
                tree.within(x, r * r, |p, d| {
                    assert_eq!(d, (p.position() - x).length_squared());
                    got.push(d);
                });
                got.sort_by(f32::total_cmp);
                let expected: Vec<f32> = all.iter().copied().filter(|d| *d < r * r).collect();
                assert_eq!(got, expected, "{name}: within {r} of {x}");
                let grid = HashGrid::build(tree.photons(), r);
                let mut g = Vec::new();
                grid.within(x, |_, d| g.push(d));
                g.sort_by(f32::total_cmp);
                assert_eq!(g, expected, "{name}: hash grid, within {r} of {x}");
                // A grid built for the larger radius 2r answers any smaller radius (PPM's shrinking
                // radii), reading only the cells the ball overlaps.
                let wide = HashGrid::build(tree.photons(), 2.0 * r);
                for fraction in [1.0f32, 0.5, 0.3, 0.05] {
                    let rr = 2.0 * r * fraction;
                    let mut g = Vec::new();
                    wide.within_radius(x, rr * rr, |_, d| g.push(d));
                    g.sort_by(f32::total_cmp);
                    let expected: Vec<f32> = all.iter().copied().filter(|d| *d < rr * rr).collect();
                    assert_eq!(g, expected, "{name}: hash grid of radius {}, within {rr} of {x}", 2.0 * r);
                }
            }
        }
    }
}

/// A query just past the middle of its cell, with an item just across the face it is nearer to
/// and within the radius: the grid must look at that neighbour, whatever the rounding padding.
#[test]
fn hash_grid_looks_across_the_nearer_face() {
    // Radius ½: cells of side 1 from the origin, which the first item fixes at (0, 0, 0). Far
    // items make the hash table large, so the wrong neighbour's bucket does not hold the item too.
    let mut items = vec![photon(Vec3A::ZERO), photon(Vec3A::new(1.000_000_2, 0.2, 0.2))];
    items.extend((0..4096).map(|i| photon(Vec3A::new(100.0 + (i % 16) as f32, 100.0 + (i / 16 % 16) as f32, 100.0 + (i / 256) as f32))));
    let grid = HashGrid::build(&items, 0.5);
    let x = Vec3A::new(0.500_000_3, 0.2, 0.2);
    let mut found = Vec::new();
    grid.within(x, |p, _| found.push(p.position()));
    assert_eq!(found, vec![items[1].position()], "the item {} away across the face", (items[1].position() - x).length());
}

/// Far from the grid's origin (thousands of cells, where a coordinate's rounding is far larger
/// than the padding of a radius), with items placed just inside and just outside the ball across
/// every face and corner of the query's cell: `within_radius` finds exactly what brute force finds,
/// for the grid's radius and smaller ones.
#[test]
fn hash_grid_is_exact_far_from_its_origin() {
    let mut rng = Rng::new(17, 3);
    // Cells of side 0.74 (not a power of two, so cell coordinates are rounded) from an origin that
    // is not zero either, which the first item fixes (it is the smallest corner).
    let grid_r = 0.37f32;
    let side = 2.0 * grid_r;
    let origin = Vec3A::new(0.1234, -0.4567, 0.789);
    let mut items = vec![photon(origin)];
    let mut queries = Vec::new();
    for _ in 0..300 {
        let cell = Vec3A::new(3000.0 + (rng.uniform() * 64.0).floor(), 2000.0 + (rng.uniform() * 64.0).floor(), 5000.0 + (rng.uniform() * 64.0).floor());
        for &r in &[grid_r, 0.2, 0.03] {
            // Query points whose ball just touches a face of their cell, within a few rounding
            // steps of the cell coordinates, on the lower or the upper side of each axis.
            let mut edge = || {
                let t = r / side + (rng.uniform() - 0.5) * 2e-3;
                if rng.uniform() < 0.5 { t } else { 1.0 - t }
            };
            let x = origin + (cell + Vec3A::new(edge(), edge(), edge())) * side;
            for k in 0..27 {
                let d = Vec3A::new((k % 3) as f32 - 1.0, (k / 3 % 3) as f32 - 1.0, (k / 9) as f32 - 1.0);
                let d = if d == Vec3A::ZERO { Vec3A::X } else { d.normalize() };
                for scale in [0.9995f32, 0.99995, 1.00005, 1.0005] {
                    items.push(photon(x + d * (r * scale)));
                }
            }
            queries.push((x, r));
        }
    }
    let grid = HashGrid::build(&items, grid_r);
    for (x, r) in queries {
        let mut got = Vec::new();
        grid.within_radius(x, r * r, |_, d| got.push(d));
        got.sort_by(f32::total_cmp);
        let mut want: Vec<f32> = items.iter().map(|p| (p.position() - x).length_squared()).filter(|&d| d < r * r).collect();
        want.sort_by(f32::total_cmp);
        assert_eq!(got, want, "within {r} of {x}");
    }
}

#[test]
fn empty_tree_and_grid_answer_nothing() {
    let tree = KdTree::build(Vec::new());
    let mut out = Vec::new();
    assert_eq!(tree.nearest(Vec3A::ZERO, 5, 1.0, &mut out), 1.0);
    assert!(out.is_empty());
    tree.within(Vec3A::ZERO, 1.0, |_, _| panic!("nothing to find"));
    assert!(tree.nearest_where(Vec3A::ZERO, 1.0, |_| true).is_none());
    HashGrid::<Photon>::build(&[], 0.1).within(Vec3A::ZERO, |_, _| panic!("nothing to find"));
}
