//! Chapter 5's benchmark: the photon kd-tree against a hash grid, on photon maps of the default
//! Cornell box with 10^5, 10^6 and 10^7 photons. Build time (2 threads), query throughput (one
//! thread, 100 000 queries at jittered photon positions): k = 50 nearest, and a fixed-radius query
//! whose radius holds about 50 photons on average; memory per photon.
//!
//! Run: `cargo bench --bench kdtree` (all three sizes), or `cargo bench --bench kdtree -- 100000`.
//!
//! Then chapter 5's k-NN side by side with the `kiddo` crate's `ImmutableKdTree` (the best-kept
//! Rust kd-tree; a dev-dependency, for this comparison only) on the queries of a real render: 2·10⁵
//! photons of the box, k = 50 within `pm`'s largest radius (0.1 of the scene's radius), at the
//! points the camera rays of a 256² render hit (in pixel order, and shuffled like final gathering's
//! scattered queries), one thread, alternated rounds, the best of each.

use cesta::chapters::kdtree::KdTree;
use cesta::hashgrid::HashGrid;
use cesta::chapters::photons::{trace_map, MapKind, PhotonSettings};
use cesta::rng::Rng;
use std::path::Path;
use std::time::Instant;

fn main() {
    cesta::app::bench::tune_allocator();
    println!("machine: {}", cesta::app::bench::machine());
    let sizes: Vec<u64> = {
        let args: Vec<u64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
        if args.is_empty() { vec![100_000, 1_000_000, 10_000_000] } else { args }
    };
    let scene = cesta::load::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml")).unwrap();
    against_kiddo(&scene);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    println!("{:>10} {:>9} {:>9} {:>12} {:>12} {:>12} {:>8} {:>8}", "photons", "kd build", "grid bld", "kNN50 q/s", "kd range q/s", "grid q/s", "kd B/ph", "grid B/ph");
    for n in sizes {
        let s = PhotonSettings { global: n, caustic: 0, max_length: 10, seed: 1, iteration: 0 };
        let mut map = pool.install(|| trace_map(&scene, &s, MapKind::Global, n));
        map.photons.truncate(n as usize);
        let photons = map.photons.clone();
        let t = Instant::now();
        let tree = pool.install(|| KdTree::build(map.photons));
        let kd_build = t.elapsed().as_secs_f64();
        // Queries: at photon positions, jittered by a little.
        let mut rng = Rng::new(9, 9);
        let queries: Vec<glam::Vec3A> = (0..100_000)
            .map(|_| photons[(rng.uniform() * photons.len() as f32) as usize % photons.len()].position() + (glam::Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) - 0.5) * 0.01)
            .collect();
        let mut out = Vec::new();
        let t = Instant::now();
        let mut r2_sum = 0.0f64;
        for q in &queries {
            r2_sum += tree.nearest(*q, 50, f32::INFINITY, &mut out) as f64;
        }
        let knn = queries.len() as f64 / t.elapsed().as_secs_f64();
        let r2 = (r2_sum / queries.len() as f64) as f32;
        let t = Instant::now();
        let mut found = 0usize;
        for q in &queries {
            tree.within(*q, r2, |_, _| found += 1);
        }
        let kd_range = queries.len() as f64 / t.elapsed().as_secs_f64();
        let t = Instant::now();
        let grid = HashGrid::build(&photons, r2.sqrt());
        let grid_build = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut found_grid = 0usize;
        for q in &queries {
            grid.within(*q, |_, _| found_grid += 1);
        }
        let grid_q = queries.len() as f64 / t.elapsed().as_secs_f64();
        assert_eq!(found, found_grid, "both structures find the same photons");
        println!(
            "{:>10} {:>8.3}s {:>8.3}s {:>12.0} {:>12.0} {:>12.0} {:>8.1} {:>8.1}   (radius {:.4}, {:.1} photons per range query)",
            n,
            kd_build,
            grid_build,
            knn,
            kd_range,
            grid_q,
            tree.bytes_per_photon(),
            grid.bytes_per_item(),
            r2.sqrt(),
            found as f64 / queries.len() as f64
        );
    }
}

/// Chapter 5's k-NN against kiddo's on the queries of a render (see the header).
fn against_kiddo(scene: &cesta::scene::Scene) {
    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    use std::num::NonZero;
    let n = 200_000;
    let s = PhotonSettings { global: n, caustic: 0, max_length: 10, seed: 1, iteration: 0 };
    let mut map = trace_map(scene, &s, MapKind::Global, n);
    map.photons.truncate(n as usize);
    let points: Vec<[f32; 3]> = map.photons.iter().map(|p| p.position().to_array()).collect();
    let tree = KdTree::build(map.photons);
    let theirs: ImmutableKdTree<f32, 3> = ImmutableKdTree::new_from_slice(&points);
    // The query points: where the camera rays of a 256² render first hit the scene.
    let cam = scene.camera.with_resolution(256, 256);
    let queries: Vec<glam::Vec3A> = (0..256 * 256)
        .filter_map(|i| scene.intersect(&cam.ray(glam::Vec2::new((i % 256) as f32 + 0.5, (i / 256) as f32 + 0.5))).map(|h| h.p))
        .collect();
    let r = 0.1 * scene.bound_radius;
    let k = 50;
    // The same points in pixel order (each query near the one before, as a camera pass asks) and
    // shuffled (scattered, as final gathering's rays ask).
    let mut shuffled = queries.clone();
    let mut rng = Rng::new(3, 4);
    for i in (1..shuffled.len()).rev() {
        shuffled.swap(i, (rng.uniform() * (i + 1) as f32) as usize % (i + 1));
    }
    for (order, queries) in [("in pixel order", &queries), ("shuffled", &shuffled)] {
        let (mut ours, mut kiddo_best) = (f64::INFINITY, f64::INFINITY);
        let (mut found_ours, mut found_theirs) = (0usize, 0usize);
        let mut out = Vec::new();
        for _ in 0..5 {
            let t = Instant::now();
            found_ours = 0;
            for q in queries {
                tree.nearest(*q, k, r * r, &mut out);
                found_ours += out.len();
            }
            ours = ours.min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            found_theirs = 0;
            for q in queries {
                found_theirs += theirs.nearest_n_within::<SquaredEuclidean>(&q.to_array(), r * r, NonZero::new(k).unwrap(), false).len();
            }
            kiddo_best = kiddo_best.min(t.elapsed().as_secs_f64());
        }
        // The same photons are found (a different one only where two lie at exactly the same distance).
        assert!((found_ours as f64 - found_theirs as f64).abs() <= 1e-4 * found_ours as f64, "{found_ours} against {found_theirs} photons found");
        let q = queries.len() as f64;
        println!(
            "k-NN on a render's {} query points {order}, {n} photons, k = {k}: chapter 5 {:.0} queries/s, kiddo {:.0} queries/s: kiddo/chapter 5 = {:.2}",
            queries.len(),
            q / ours,
            q / kiddo_best,
            ours / kiddo_best
        );
    }
}
