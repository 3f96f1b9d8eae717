//! Chapter 2's two light paths at once: `LightTracer::trace_pair` through
//! `render::for_each_light_path_pair` gives the frame that one path at a time gives, to the bit
//! (the same splats, added to each pixel in the same order).

mod common;

use cesta::chapters::lt::LightTracer;
use cesta::film::Frame;
use cesta::render::{for_each_light_path, for_each_light_path_pair, Settings};
use glam::Vec3A;

fn bits(frame: &Frame) -> Vec<[u32; 3]> {
    frame.pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
}

/// In a scene with an area light (its own surface joined to the camera), with a point light, and
/// with a sun, at full length and cut short, for path counts that fill blocks of paths evenly and
/// oddly.
#[test]
fn two_light_paths_at_once_are_two_light_paths() {
    for name in ["cornell-box.toml", "cornell-small-spheres-point.toml", "cornell-small-spheres-sun.toml"] {
        let scene = common::shipped(name, Some((48, 48)));
        for (max_length, count) in [(10, 2304), (2, 2049), (1, 3), (10, 1)] {
            let settings = Settings { max_length, seed: 9, ..Settings::default() };
            let paths = count as f32;
            let mut single = Frame::new(48, 48);
            for_each_light_path(&settings, 2, count, &mut single, |_, rng, splats| LightTracer::trace(&scene, &settings, paths, rng, splats));
            let mut paired = Frame::new(48, 48);
            for_each_light_path_pair(&settings, 2, count, &mut paired, |rng, splats| LightTracer::trace(&scene, &settings, paths, rng, splats), |rngs, splats| {
                LightTracer::trace_pair(&scene, &settings, paths, rngs, splats);
            });
            assert!(bits(&paired) == bits(&single), "{name}, max length {max_length}, {count} paths: the frames differ");
            let lit = single.pixels.iter().filter(|p| p.max_element() > 0.0).count();
            assert!(count < 100 || lit > 200, "{name}, max length {max_length}: {lit} pixels lit, too few to test");
        }
    }
}

/// The pair loop's own bookkeeping: the second path's splats, and the invalid ones it counts, join
/// the first's.
#[test]
fn paired_light_paths_keep_their_splats_and_rejections() {
    let settings = Settings::default();
    let value = |i: u32| if i.is_multiple_of(3) { Vec3A::NAN } else { Vec3A::splat(i as f32) };
    let mut single = Frame::new(4, 4);
    let mut next = std::sync::atomic::AtomicU32::new(0);
    for_each_light_path(&settings, 0, 101, &mut single, |i, _, splats| {
        splats.add((i % 16) as u32, value(i as u32));
        splats.add(((i + 5) % 16) as u32, value(i as u32 + 1));
    });
    // Paths do not know their index in the pair loop: count them as they come, in order within a
    // block (one block here).
    let mut paired = Frame::new(4, 4);
    let take = |n: &std::sync::atomic::AtomicU32| n.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = |splats: &mut cesta::render::Splats, i: u32| {
        splats.add(i % 16, value(i));
        splats.add((i + 5) % 16, value(i + 1));
    };
    for_each_light_path_pair(&settings, 0, 101, &mut paired, |_, splats| path(splats, take(&next)), |_, [a, b]| {
        let i = take(&next);
        let j = take(&next);
        // Interleaved, as two paths traced side by side splat.
        a.add(i % 16, value(i));
        b.add(j % 16, value(j));
        a.add((i + 5) % 16, value(i + 1));
        b.add((j + 5) % 16, value(j + 1));
    });
    assert_eq!(*next.get_mut(), 101);
    assert!(bits(&paired) == bits(&single), "the frames differ");
    assert_eq!(paired.rejected, single.rejected);
    assert!(single.rejected > 30);
}
