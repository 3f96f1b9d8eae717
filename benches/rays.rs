//! Ray casting alone: closest-hit and shadow rays per second on the five glossy reference variants,
//! single-threaded, with the BVH and without it (every triangle tested, eight at a time: the
//! "brute" columns). The rays are those a path tracer casts after its first bounce: from the first camera hit, in a cosine-distributed
//! direction about the normal (closest hit), and from that point to a uniformly chosen other hit
//! (a shadow segment). Fixed seed; the rays are made before the clock starts.
//!
//! Run: `cargo bench --bench rays`.

use cesta::geometry::Ray;
use cesta::math::Frame;
use cesta::rng::Rng;
use cesta::sampling::sample_cos_hemisphere;
use cesta::scene::{Intersection, Scene};
use glam::Vec2;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const RAYS: usize = 1 << 20;

/// First camera hits, one per jittered raster position.
fn first_hits(scene: &Scene, rng: &mut Rng) -> Vec<Intersection> {
    let cam = &scene.camera;
    let mut hits = Vec::with_capacity(RAYS);
    while hits.len() < RAYS {
        let u = rng.uniform2() * Vec2::new(cam.width as f32, cam.height as f32);
        if let Some(h) = scene.intersect(&Ray::new(cam.position, cam.direction(u))) {
            hits.push(h);
        }
    }
    hits
}

/// Mega-rays per second of `f` over `rays`.
fn rate<T>(rays: &[T], mut f: impl FnMut(&T) -> bool) -> f64 {
    let start = Instant::now();
    let mut n = 0usize;
    for r in rays {
        n += usize::from(f(r));
    }
    black_box(n);
    rays.len() as f64 / start.elapsed().as_secs_f64() / 1e6
}

fn main() {
    cesta::app::bench::tune_allocator();
    println!("{:40} {:>7} {:>12} {:>12} {:>12} {:>12}", "scene", "prims", "closest M/s", "brute M/s", "shadow M/s", "brute M/s");
    for file in cesta::app::cli::REFERENCE_SCENES.split(',') {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or(file);
        let mut scene = cesta::load::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let mut rng = Rng::new(7, 1);
        let hits = first_hits(&scene, &mut rng);
        let bounces: Vec<Ray> = hits
            .iter()
            .map(|h| {
                let n = if h.wo.dot(h.ng) > 0.0 { h.ng } else { -h.ng };
                h.spawn(Frame::new(n).to_world(sample_cos_hemisphere(rng.uniform2())))
            })
            .collect();
        let shadows: Vec<(Vec3Pair, [u32; 2])> = hits
            .iter()
            .map(|h| {
                let other = &hits[(rng.next_u32() as usize) % hits.len()];
                ((h.p + h.ng * 1e-3, other.p + other.ng * 1e-3), [h.prim, other.prim])
            })
            .collect();
        let mut row = Vec::new();
        for brute in [false, true] {
            scene.set_brute_force(brute);
            row.push(rate(&bounces, |r| scene.intersect(r).is_some()));
        }
        for brute in [false, true] {
            scene.set_brute_force(brute);
            row.push(rate(&shadows, |&((a, b), skip)| scene.segment_clear(a, b, skip)));
        }
        let prims = scene.primitives().len();
        println!("{:40} {:>7} {:>12.2} {:>12.2} {:>12.2} {:>12.2}", name, prims, row[0], row[1], row[2], row[3]);
    }
}

type Vec3Pair = (glam::Vec3A, glam::Vec3A);
