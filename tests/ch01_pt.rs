//! Chapter 1's two paths at once: `PathTracer::radiance_pair` gives the two estimates that two
//! calls of `radiance` give, to the bit, and `render::for_each_pixel_pair` hands every pixel its
//! own random stream and stores each estimate where the one-at-a-time loop does (rows of odd
//! width end on a single pixel).

mod common;

use cesta::chapters::pt::PathTracer;
use cesta::film::Frame;
use cesta::render::{camera_rng, for_each_pixel, for_each_pixel_pair, Settings};
use cesta::rng::Rng;
use cesta::sampling::Heuristic;
use glam::{UVec2, Vec3A};

/// For 400 pairs of neighbouring pixels, the pair's estimates are the single paths' bits: in a
/// scene with area lights (emitter hits weighed by MIS), with only a point light (those skipped),
/// and with a background light, at full length and cut short.
#[test]
fn two_paths_at_once_are_two_paths() {
    for name in ["cornell-box.toml", "cornell-large-glass-point.toml", "cornell-small-spheres-background.toml"] {
        let scene = common::shipped(name, Some((64, 64)));
        let pt = PathTracer::new(&scene);
        for (max_length, heuristic) in [(10, Heuristic::Power), (3, Heuristic::Balance), (1, Heuristic::Power)] {
            let settings = Settings { max_length, heuristic, seed: 5 };
            let mut lit = 0;
            for i in 0..400u64 {
                let rng = |k: u64| camera_rng(&settings, 0, k);
                let ray = |k: u64, rng: &mut Rng| scene.camera.ray(UVec2::new((k % 64) as u32, (k / 64) as u32).as_vec2() + rng.uniform2());
                let (a, b) = (2 * i, 2 * i + 1);
                let one = |k: u64| {
                    let mut r = rng(k);
                    let ray = ray(k, &mut r);
                    (pt.radiance(&scene, &settings, ray, &mut r), r.next_u32())
                };
                let (mut ra, mut rb) = (rng(a), rng(b));
                let rays = [ray(a, &mut ra), ray(b, &mut rb)];
                let [la, lb] = pt.radiance_pair(&scene, &settings, rays, [&mut ra, &mut rb]);
                // Each stream was also left where the single path leaves it.
                let got = [(la, ra.next_u32()), (lb, rb.next_u32())];
                let want = [one(a), one(b)];
                for ((l, next), (m, next_m)) in got.into_iter().zip(want) {
                    assert_eq!((l.to_array().map(f32::to_bits), next), (m.to_array().map(f32::to_bits), next_m), "{name}, max length {max_length}, pair {i}");
                    lit += usize::from(l.max_element() > 0.0);
                }
            }
            // One segment sees only the lights the camera sees: no test of the bounces.
            assert!(max_length == 1 || lit > 80, "{name}, max length {max_length}: only {lit} of 800 paths found light, too few to test");
        }
    }
}

/// What the pixel loop hands a pair and does with its estimates: each pixel's own stream, the
/// estimates stored in order, invalid ones counted; on a row of odd width the last pixel goes to
/// `one`. The frame equals `for_each_pixel`'s, pixel for pixel.
#[test]
fn pixel_pairs_fill_the_frame_as_single_pixels_do() {
    let settings = Settings::default();
    let value = |px: UVec2, rng: &mut Rng| if px.x == 3 && px.y == 1 { Vec3A::NAN } else { Vec3A::new(px.x as f32, px.y as f32, rng.uniform()) };
    for (w, h) in [(6, 3), (7, 3), (1, 2)] {
        let mut single = Frame::new(w, h);
        for_each_pixel(&settings, 4, &mut single, value);
        let mut paired = Frame::new(w, h);
        let singles = std::sync::atomic::AtomicU32::new(0);
        for_each_pixel_pair(
            &settings,
            4,
            &mut paired,
            |px, rng| {
                singles.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                value(px, rng)
            },
            |[a, b], [ra, rb]| {
                assert_eq!(b, a + UVec2::X, "a pair is two neighbours in a row");
                [value(a, ra), value(b, rb)]
            },
        );
        assert_eq!(paired.pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<_>>(), single.pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<_>>(), "{w}×{h}");
        assert_eq!((paired.rejected, single.rejected), (u64::from(w > 3), u64::from(w > 3)), "{w}×{h}");
        assert_eq!(singles.into_inner(), if w % 2 == 1 { h } else { 0 }, "{w}×{h}: the single pixels are the odd rows' last");
    }
}
