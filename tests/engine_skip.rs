//! Skipped work leaves the answer unchanged: scenes of at most 24 primitives are intersected
//! without the BVH, their triangles eight at a time (`cesta info` lists it; `cargo bench --bench
//! rays` times it), and every ray finds the same hit either way.

mod common;
use cesta::geometry::Ray;
use cesta::rng::Rng;
use cesta::sampling::sample_uniform_sphere;
use cesta::scene::Scene;
use common::*;
use glam::Vec3A;

/// Casts `rays` with and without the BVH and asserts the same closest hits (primitive, distance
/// and point, to the bit) and the same answers for shadow rays ending at `t_max`. The rays from
/// `on_edges` on start on an edge of the box (see below): there a shadow ray that skips the walls
/// may find no occluder where testing them finds the neighbouring wall at a distance within the
/// rounding error, a false hit; the reverse must never happen.
fn same_hits_both_ways(scene: &mut Scene, rays: &[Ray], t_max: f32, on_edges: usize) -> usize {
    let short = |r: &Ray| Ray { t_max, ..*r };
    let cast = |scene: &Scene| {
        let hits: Vec<_> = rays.iter().map(|r| scene.intersect(r).map(|h| (h.prim, h.t.to_bits(), h.p.to_array().map(f32::to_bits)))).collect();
        let occluded: Vec<bool> = rays.iter().map(|r| scene.occluded(&short(r))).collect();
        (hits, occluded)
    };
    let was = scene.brute_force();
    scene.set_brute_force(true);
    let (direct, occluded_direct) = cast(scene);
    scene.set_brute_force(false);
    let (bvh, occluded_bvh) = cast(scene);
    scene.set_brute_force(was);
    assert_eq!(direct, bvh);
    assert_eq!(occluded_direct[..on_edges], occluded_bvh[..on_edges]);
    let false_hits = (on_edges..rays.len()).filter(|&i| occluded_direct[i] != occluded_bvh[i]).inspect(|&i| assert!(!occluded_direct[i], "ray {i}")).count();
    assert!(false_hits * 1000 < rays.len().max(1), "{false_hits} false hits");
    assert!(occluded_direct.iter().any(|o| *o) && occluded_direct.iter().any(|o| !*o));
    direct.iter().filter(|h| h.is_some()).count()
}

#[test]
fn direct_intersection_finds_the_bvh_hits() {
    let mut scene = shipped("furnace.toml", Some((32, 32)));
    assert!(scene.brute_force(), "3 spheres: the furnace is intersected directly");
    assert!(cesta::app::cli::info_text(std::path::Path::new("furnace.toml"), &scene).contains("BVH traversal (3 primitives"));
    let mut rng = Rng::new(5, 5);
    let rays: Vec<Ray> = (0..20_000)
        .map(|_| {
            let o = (Vec3A::from(rng.uniform2().extend(rng.uniform())) - 0.5) * 3.0;
            Ray::new(o, sample_uniform_sphere(rng.uniform2()))
        })
        .collect();
    let hits = same_hits_both_ways(&mut scene, &rays, 0.7, rays.len());
    assert!(hits > 2_000 && hits < 19_000, "a fair share of rays hit the spheres: {hits}");
    // And the image, bit for bit.
    let a = render(&scene, "bdpt", 2, 3, 10, 0);
    scene.set_brute_force(false);
    let b = render(&scene, "bdpt", 2, 3, 10, 0);
    assert_eq!(a.pixels, b.pixels);
}

/// The triangle packets against the BVH's one-by-one test, and shadow rays that skip the walls
/// between points inside the box against those that test them: rays through the box and from
/// outside it, and rays that start on its edges, a few ulps inside, where the neighbouring wall
/// lies within the rounding error. There only the conservative bound on t rejects that wall, and
/// the packets must make it lane for lane as the one-by-one test does (without it in the packets,
/// this test fails).
#[test]
fn triangle_packets_find_the_bvh_hits() {
    let mut scene = shipped("cornell-small-spheres-point.toml", Some((32, 32)));
    assert!(scene.brute_force(), "12 primitives: intersected directly");
    assert_eq!(scene.info.hull_faces, 10, "the five walls are the hull");
    let mut rng = Rng::new(9, 2);
    // Origins inside the box and, about half of them, outside: shadow rays through a wall.
    let mut rays: Vec<Ray> = (0..20_000)
        .map(|_| {
            let o = (Vec3A::from(rng.uniform2().extend(rng.uniform())) - 0.5) * 3.2;
            Ray::new(o, sample_uniform_sphere(rng.uniform2()))
        })
        .collect();
    let on_edges = rays.len();
    // From points on the box's edges, where two walls meet: rays that start on one wall without
    // the usual offset, so the other wall is hit (or not) within the rounding error.
    let (lo, hi) = (scene.bounds.min, scene.bounds.max);
    for _ in 0..20_000 {
        let (u, axis) = (rng.uniform(), (rng.next_u32() % 3) as usize);
        let mut target = Vec3A::select(glam::BVec3A::new(rng.uniform() < 0.5, rng.uniform() < 0.5, rng.uniform() < 0.5), lo, hi);
        target[axis] = lo[axis] + u * (hi[axis] - lo[axis]);
        let Some(h) = scene.intersect(&Ray::new(Vec3A::ZERO, target.normalize())) else { continue };
        let o = h.p * (1.0 - 4e-7 * rng.uniform()); // up to a few ulps inside
        rays.push(Ray { skip: [h.prim, cesta::geometry::NO_PRIM], ..Ray::new(o, sample_uniform_sphere(rng.uniform2())) });
    }
    assert!(rays.len() > 25_000, "the edge rays reach a wall: {}", rays.len());
    let hits = same_hits_both_ways(&mut scene, &rays, 0.5, on_edges);
    assert!(hits > 15_000, "rays hit the box (which is open towards the camera): {hits}");
}

#[test]
fn larger_scenes_keep_the_bvh() {
    // Measured (`cargo bench --bench rays`): on the 11–22 primitives of the reference boxes the
    // packets cast rays 1.03–1.2× as fast as the 4-wide BVH; the pool's 45 000 triangles need it.
    assert!(shipped("cornell-small-spheres-sun.toml", Some((8, 8))).brute_force());
    assert!(!shipped("pool-caustic.toml", Some((8, 8))).brute_force());
}

/// The furnace with its diffuse sphere turned to a mirror: only mirror and glass under a uniform
/// background, so no light path can be joined to the camera.
fn specular_furnace() -> cesta::scene::Scene {
    let text = shipped_text("furnace.toml").replacen("material = \"white\"", "material = \"mirror\"", 1);
    let mut s = cesta::load::load_str(&text, &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/furnace.toml")).unwrap();
    s.camera = s.camera.with_resolution(24, 24);
    s
}

/// Light subpaths are skipped where nothing they reach can be joined (only specular surfaces, no
/// area light): `bdpt`, `vcm` and `bpm` give the same image bit for bit with and without them (the
/// light half of a sample has its own random numbers), `lt` gives black, as it must, and the
/// white furnace stays white.
#[test]
fn light_subpaths_are_skipped_where_nothing_can_join_them() {
    use cesta::chapters::{bdpt::Bdpt, bpm::Bpm, vcm::Vcm};
    use cesta::render::{render_with_threads, Algorithm, Settings, Stop};
    let scene = specular_furnace();
    assert!(!scene.info.light_paths_contribute());
    assert!(cesta::app::cli::info_text(std::path::Path::new("f.toml"), &scene).contains("bdpt: skipped light subpaths: no diffuse or glossy surface"));
    let settings = Settings { seed: 4, max_length: 12, ..Settings::default() };
    let run = |a: &dyn Algorithm| render_with_threads(&scene, a, &settings, Stop::Iterations(3), 2, false, None).0.image();
    let entry = |n: &str| cesta::chapters::find(n).unwrap().with_defaults(&scene, &settings);
    let skipping = Bdpt::new(&scene);
    assert!(!skipping.light_subpaths && entry("bdpt").skipped().iter().any(|n| n.starts_with("skipped light subpaths")));
    let full = Bdpt { light_subpaths: true, ..Bdpt::new(&scene) };
    let a = run(&skipping);
    assert_eq!(a.pixels, run(&full).pixels, "bdpt");
    let merge_radius = cesta::chapters::bpm::MergeRadius::default();
    let vcm = |light_subpaths| Vcm { bdpt: Bdpt { light_subpaths, ..Bdpt::new(&scene) }, connections: true, merge: true, merge_radius, kd_tree: false, skipped_merging: false };
    assert_eq!(run(&vcm(false)).pixels, run(&vcm(true)).pixels, "vcm");
    let bpm = |light_subpaths| Bpm { hittable_lights: true, merge_radius, kd_tree: false, light_subpaths };
    assert_eq!(run(&bpm(false)).pixels, run(&bpm(true)).pixels, "bpm");
    // The furnace's answer: every pixel sees the background through mirror and glass, radiance 1.
    let (m, se) = mean_and_stderr(&a);
    assert!((m - 1.0).abs() < 0.02 && se < 0.01, "bdpt mean {m} ± {se}");
    let lt = entry("lt");
    assert!(lt.skipped().iter().any(|n| n.starts_with("skipped light tracing")));
    assert!(run(lt.as_ref()).pixels.iter().all(|p| *p == glam::Vec3A::ZERO), "lt cannot see ... S E paths");
    // Where one diffuse surface is left, nothing is skipped.
    let box_ = shipped("furnace.toml", Some((8, 8)));
    assert!(box_.info.light_paths_contribute() && Bdpt::new(&box_).light_subpaths);
}

/// A ray that enters a glass sphere no other primitive reaches into meets its far side first: the
/// closest hit takes it without a search (`Scene::through_ball`) and finds what the search finds,
/// to the bit. Where the sphere rests on the floor, a chord that ends near the floor may touch it
/// within the rounding error: there the search is made.
#[test]
fn rays_into_empty_balls_find_the_searched_hits() {
    use cesta::geometry::NO_PRIM;
    for (file, balls) in [("cornell-large-glass-point.toml", 1), ("cornell-small-spheres-point.toml", 1)] {
        let mut scene = shipped(file, Some((16, 16)));
        assert_eq!(scene.info.empty_balls, balls, "{file}: the glass sphere stands apart, on the floor");
        let mut rng = Rng::new(5, 1);
        let mut rays = Vec::new();
        let (mut bottom, mut skipped) = (0, 0);
        for (prim, p) in scene.primitives().iter().enumerate() {
            let cesta::scene::Shape::Sphere { centre, radius, .. } = p.shape else { continue };
            if !matches!(scene.materials[p.material as usize].model, cesta::bsdf::Model::Dielectric { .. }) {
                continue; // rays do not enter the mirror sphere
            }
            for k in 0..20_000 {
                // A point of the sphere reached from its centre (the far side of that ray), then a
                // ray from it inwards: in a random direction, or (one in four) towards the bottom,
                // where the sphere touches the floor.
                let u = sample_uniform_sphere(rng.uniform2());
                let u = if k % 4 == 0 { Vec3A::new(u.x * 0.3, u.y * 0.3, -1.0).normalize() } else { u };
                let Some(h) = scene.intersect(&Ray::new(centre, u)) else { continue };
                assert_eq!(h.prim, prim as u32);
                let d = if k % 4 == 0 { (centre - Vec3A::Z * radius - h.p).normalize() } else { sample_uniform_sphere(rng.uniform2()) };
                let d = if d.dot(h.p - centre) < 0.0 { d } else { -d };
                let ray = h.spawn(d);
                assert_eq!(ray.skip, [prim as u32, NO_PRIM]);
                let fast = scene.through_ball(&ray).is_some();
                if k % 4 == 0 {
                    bottom += 1;
                    skipped += usize::from(!fast);
                }
                rays.push(ray);
            }
        }
        let cast = |scene: &Scene| -> Vec<_> { rays.iter().map(|r| scene.intersect(r).map(|h| (h.prim, h.t.to_bits(), h.p.to_array().map(f32::to_bits)))).collect() };
        let with = cast(&scene);
        let answered = rays.iter().filter(|r| scene.through_ball(r).is_some()).count();
        scene.set_empty_balls(false);
        assert!(rays.iter().all(|r| scene.through_ball(r).is_none()));
        let differ = with.iter().zip(cast(&scene)).filter(|(a, b)| **a != *b).count();
        assert_eq!(differ, 0, "{file}: rays whose hit differs from the search's");
        assert!(answered * 10 > rays.len() * 6, "{file}: most rays into a sphere are answered without a search ({answered} of {})", rays.len());
        assert!(skipped * 10 > bottom * 9, "{file}: chords that end at the floor are searched ({skipped} of {bottom})");
    }
}

/// Many glass spheres: at most eight are crossed without a search (each ray looks its sphere up
/// among them).
#[test]
fn empty_balls_are_capped() {
    let mut text = shipped_text("cornell-large-glass-point.toml");
    for k in 0..11 {
        let x = -1.0 + 0.18 * k as f32;
        text += &format!("\n[[objects]]\ntype = \"sphere\"\ncentre = [{x}, -1.0, 0.8]\nradius = 0.05\nmaterial = \"glass\"\n");
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-large-glass-point.toml");
    let scene = cesta::load::load_str(&text, &path).unwrap();
    assert_eq!(scene.info.empty_balls, 8, "12 glass spheres, all apart");
}

/// The hull's two shortcuts (`cesta info` lists them) leave every answer unchanged, to the bit:
/// the closest hit of a ray that reaches a sphere through the inside of the box, found without
/// testing the walls, and shadow rays between surface points, whose ends are not tested for being
/// inside the box. The rays are those a renderer casts (from the camera, and bounces off every
/// surface), rays from outside the box, and rays from the walls just above the floor to the
/// spheres' lowest points, where they rest on the floor: there a ray meets the sphere and the
/// floor within the rounding error, and the walls must be tested.
#[test]
fn hull_shortcuts_find_the_searched_hits() {
    use cesta::sampling::sample_cos_hemisphere;
    for file in ["cornell-large-glass-point.toml", "cornell-small-spheres-point.toml", "cornell-large-mirror-ceiling.toml"] {
        let mut scene = shipped(file, Some((64, 64)));
        let info = cesta::app::cli::info_text(std::path::Path::new(file), &scene);
        assert!(info.contains("(every point on a surface is)") && info.contains("reach a sphere through the inside of the hull"), "{file}: {info}");
        let bottoms: Vec<Vec3A> = scene
            .primitives()
            .iter()
            .filter_map(|p| match p.shape {
                cesta::scene::Shape::Sphere { centre, radius, .. } => Some(centre - Vec3A::Z * radius),
                _ => None,
            })
            .collect();
        let mut rng = Rng::new(3, 7);
        let mut rays: Vec<Ray> = (0..64 * 64).map(|i| scene.camera.ray(glam::Vec2::new((i % 64) as f32, (i / 64) as f32) + rng.uniform2())).collect();
        let mut points = Vec::new();
        for k in 0..30_000 {
            let Some(h) = scene.intersect(&rays[k % rays.len()]) else { continue };
            let n = h.facing_normal();
            let d = cesta::math::Frame::new(n).to_world(sample_cos_hemisphere(rng.uniform2()));
            if d.dot(n) > 0.0 {
                rays.push(h.spawn(d));
                points.push(h);
            }
        }
        let rendered = rays.len();
        // From outside the box (most of them behind a wall) to the spheres.
        for k in 0..4_000 {
            let b = bottoms[k % bottoms.len()] + Vec3A::Z * 0.3;
            let o = b + sample_uniform_sphere(rng.uniform2()) * 3.0;
            rays.push(Ray::new(o, (b - o).normalize()));
        }
        let mut aimed = 0;
        for k in 0..20_000 {
            // A wall point a little above the floor, found from beside a sphere's lowest point,
            // and from it a ray back to within a hundredth (every other ray: half a thousandth)
            // of that point, up to 10⁻⁶ above it.
            let b = bottoms[k % bottoms.len()];
            let (phi, up) = (std::f32::consts::TAU * rng.uniform(), 1e-3 * rng.uniform());
            let out = Vec3A::new(phi.cos(), phi.sin(), 0.0);
            let Some(w) = scene.intersect(&Ray::new(b + out * 0.05 + Vec3A::Z * 1e-4, (out + Vec3A::Z * up).normalize())) else { continue };
            let target = b + Vec3A::from((rng.uniform2() - 0.5).extend(0.0)) * if k % 2 == 0 { 2e-2 } else { 1e-3 } + Vec3A::Z * 1e-6 * rng.uniform();
            let d = (target - w.p).normalize();
            let on_wall = matches!(scene.primitives()[w.prim as usize].shape, cesta::scene::Shape::Triangle { .. });
            if on_wall && d.dot(w.facing_normal()) > 0.0 {
                aimed += 1;
                rays.push(w.spawn(d));
            }
        }
        let segments: Vec<_> = points.iter().zip(points.iter().rev()).map(|(a, b)| (a.p, b.p, [a.prim, b.prim])).collect();
        let cast = |scene: &Scene| -> (Vec<_>, Vec<bool>) {
            let hits = rays.iter().map(|r| scene.intersect(r).map(|h| (h.prim, h.t.to_bits(), h.p.to_array().map(f32::to_bits)))).collect();
            let clear = segments.iter().map(|&(a, b, skip)| scene.segment_clear(a, b, skip)).collect();
            (hits, clear)
        };
        let skipped = rays[..rendered].iter().filter(|r| scene.skips_hull_faces(r)).count();
        let near_floor = rays.iter().filter(|r| scene.intersect(r).is_some_and(|h| bottoms.iter().any(|b| (h.p - *b).length() < 1e-2))).count();
        let (hits, clear) = cast(&scene);
        scene.set_hull_shortcuts(false);
        assert!(rays.iter().all(|r| !scene.skips_hull_faces(r)));
        let (searched, tested) = cast(&scene);
        let differ = hits.iter().zip(&searched).filter(|(a, b)| a != b).count();
        assert_eq!(differ, 0, "{file}: closest hits that differ from the search's");
        assert_eq!(clear, tested, "{file}: shadow rays");
        assert!(clear.iter().any(|c| *c) && clear.iter().any(|c| !*c), "{file}: both kinds of shadow ray");
        assert!(skipped * 10 > rendered, "{file}: a renderer's rays that skip the walls: {skipped} of {rendered}");
        assert!(aimed > 10_000 && near_floor > 1_000, "{file}: rays that end where a sphere rests on the floor: {near_floor} of {aimed}");
    }
}
