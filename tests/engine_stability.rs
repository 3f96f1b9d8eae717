//! Numerical stability: watertight meshes, self-intersection at every scale, tiny and huge spheres,
//! grazing rays, extreme indices of refraction, and the film's refusal of non-finite samples.

use cesta::bsdf::{Bsdf, Material, Mode, Model};
use cesta::camera::Camera;
use cesta::film::Frame;
use cesta::geometry::Ray;
use cesta::render::{for_each_light_path, for_each_pixel, Settings};
use cesta::rng::Rng;
use cesta::scene::{Scene, SceneBuilder, Shape};
use glam::Vec3A;

fn diffuse() -> Material {
    Material { name: "d".into(), model: Model::Diffuse { albedo: Vec3A::splat(0.5) }, two_sided: true }
}

fn camera() -> Camera {
    Camera::new(Vec3A::new(0.0, -10.0, 0.0), Vec3A::Y, Vec3A::Z, 40.0, 8, 8)
}

/// A closed icosphere mesh (recursively subdivided octahedron), radius `r`, centre `c`.
fn icosphere(levels: u32, r: f32, c: Vec3A) -> Vec<[Vec3A; 3]> {
    let mut tris: Vec<[Vec3A; 3]> = Vec::new();
    let (x, y, z) = (Vec3A::X, Vec3A::Y, Vec3A::Z);
    for sx in [-1.0f32, 1.0] {
        for sy in [-1.0f32, 1.0] {
            for sz in [-1.0f32, 1.0] {
                tris.push([x * sx, y * sy, z * sz]);
            }
        }
    }
    for _ in 0..levels {
        let mut next = Vec::new();
        for t in &tris {
            let m = |a: Vec3A, b: Vec3A| ((a + b) * 0.5).normalize();
            let (a, b, cc) = (t[0], t[1], t[2]);
            let (ab, bc, ca) = (m(a, b), m(b, cc), m(cc, a));
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, cc], [ab, bc, ca]]);
        }
        tris = next;
    }
    tris.iter().map(|t| t.map(|v| c + v * r)).collect()
}

fn mesh_scene(tris: &[[Vec3A; 3]]) -> Scene {
    let mut b = SceneBuilder { materials: vec![diffuse()], ..Default::default() };
    for t in tris {
        b.add(Shape::Triangle { p: *t }, 0, Vec3A::ZERO, None);
    }
    b.build(camera())
}

/// Rays from inside a closed mesh never escape — including rays aimed exactly at shared vertices and
/// edges, at scales from 1e-4 to 1e4.
#[test]
fn closed_mesh_never_leaks() {
    for &scale in &[1e-4f32, 1.0, 1e4] {
        let c = Vec3A::new(0.3, -0.2, 0.1) * scale;
        let tris = icosphere(3, scale, c);
        let scene = mesh_scene(&tris);
        let mut targets: Vec<Vec3A> = Vec::new();
        for t in &tris {
            targets.extend([t[0], t[1], t[2], (t[0] + t[1]) * 0.5, (t[1] + t[2]) * 0.5]);
        }
        let mut rng = Rng::new(1, 2);
        let mut leaks = 0;
        let mut total = 0;
        for o in [c, c + Vec3A::new(0.31, 0.2, -0.4) * scale] {
            for &tg in &targets {
                total += 1;
                if scene.intersect(&Ray::new(o, (tg - o).normalize())).is_none() {
                    leaks += 1;
                }
            }
            for _ in 0..20_000 {
                total += 1;
                let d = cesta::sampling::sample_uniform_sphere(rng.uniform2());
                if scene.intersect(&Ray::new(o, d)).is_none() {
                    leaks += 1;
                }
            }
        }
        assert_eq!(leaks, 0, "scale {scale}: {leaks} of {total} rays escaped the closed mesh");
    }
}

/// Paths bouncing inside a closed mesh (diffuse reflection from each hit, spawned with the offset
/// origin) never escape and never start on the wrong side of the surface, at any scale.
#[test]
fn bouncing_inside_closed_mesh_no_self_intersection() {
    for &scale in &[1e-4f32, 1e-2, 1.0, 1e2, 1e4] {
        let c = Vec3A::new(1.0, 2.0, 3.0) * scale;
        let scene = mesh_scene(&icosphere(2, scale, c));
        let mut rng = Rng::new(7, 3);
        let mut ray = Ray::new(c, Vec3A::new(0.3, 0.5, 0.8).normalize());
        for bounce in 0..20_000 {
            let hit = scene.intersect(&ray).unwrap_or_else(|| panic!("scale {scale}: escaped at bounce {bounce}"));
            // A false self-intersection would put the origin on the wrong side: the next hit would then
            // be reached from outside (or never). Every hit must be reached from inside, t > 0.
            let outward = if hit.ng.dot(hit.p - c) > 0.0 { hit.ng } else { -hit.ng };
            assert!(hit.t > 0.0 && ray.d.dot(outward) > 0.0, "scale {scale}: hit from outside (t = {}) at bounce {bounce}", hit.t);
            // Inward-facing hemisphere around the (outward) normal, flipped to the side the ray came from.
            let n = if hit.ng.dot(hit.wo) > 0.0 { hit.ng } else { -hit.ng };
            let local = cesta::sampling::sample_cos_hemisphere(rng.uniform2());
            let d = cesta::math::Frame::new(n).to_world(local).normalize();
            ray = hit.spawn(d);
        }
    }
}

/// Spheres from 1e-4 to 1e4 in radius, far from the origin: hit points lie on the surface, rays
/// leaving outward never hit again, rays going inward hit the far side at the chord length.
#[test]
fn tiny_and_huge_spheres() {
    for &r in &[1e-4f32, 1e-2, 1.0, 1e2, 1e4] {
        let centre = Vec3A::new(3.0, -2.0, 1.0) * r.max(1.0);
        let mut b = SceneBuilder { materials: vec![diffuse()], ..Default::default() };
        b.add(Shape::Sphere { centre, radius: r, inward: false }, 0, Vec3A::ZERO, None);
        let scene = b.build(camera());
        let mut rng = Rng::new(11, 5);
        for _ in 0..5000 {
            let dir = cesta::sampling::sample_uniform_sphere(rng.uniform2());
            let o = centre - dir * (3.0 * r);
            let ray = Ray::new(o, (centre + cesta::sampling::sample_uniform_sphere(rng.uniform2()) * 0.5 * r - o).normalize());
            let hit = scene.intersect(&ray).expect("aimed inside the sphere");
            let dist = (hit.p - centre).length();
            assert!((dist - r).abs() <= 1e-5 * r.max(centre.length()), "r {r}: hit at distance {dist}");
            // Leaving outward: never hits again.
            let out = cesta::math::reflect(hit.wo, hit.ng);
            assert!(scene.intersect(&hit.spawn(out)).is_none(), "r {r}: outward ray re-hit the sphere");
            // Going inward: the far side, at the chord length 2 r cos θ.
            let inward = -hit.wo;
            let h2 = scene.intersect(&hit.spawn(inward)).expect("inward ray must hit the far side");
            let chord = 2.0 * r * hit.ng.dot(hit.wo);
            assert!((h2.t - chord).abs() <= 1e-3 * r + 1e-5 * centre.length(), "r {r}: chord {} vs {chord}", h2.t);
        }
    }
}

/// Rays grazing a plane at angles down to 1e-6 rad: the hit is finite and on the plane, and a ray
/// spawned from it on the front side never hits the plane again.
#[test]
fn grazing_rays() {
    let mut b = SceneBuilder { materials: vec![diffuse()], ..Default::default() };
    let s = 100.0;
    b.add(Shape::Triangle { p: [Vec3A::new(-s, -s, 0.0), Vec3A::new(s, -s, 0.0), Vec3A::new(s, s, 0.0)] }, 0, Vec3A::ZERO, None);
    b.add(Shape::Triangle { p: [Vec3A::new(s, s, 0.0), Vec3A::new(-s, s, 0.0), Vec3A::new(-s, -s, 0.0)] }, 0, Vec3A::ZERO, None);
    let scene = b.build(camera());
    for k in 0..60 {
        let angle = 10f32.powf(-(k as f32) / 10.0); // 1 … 1e-6 rad
        for phi in [0.0f32, 0.7, 2.0, 4.0] {
            let d = Vec3A::new(angle.cos() * phi.cos(), angle.cos() * phi.sin(), -angle.sin());
            let o = Vec3A::new(0.1, 0.2, 0.0) - d * (1.0 / d.z.abs()).min(50.0) * 1e-3;
            let Some(hit) = scene.intersect(&Ray::new(o, d)) else { continue };
            assert!(hit.p.is_finite() && hit.p.z.abs() < 1e-4, "angle {angle}: hit {:?}", hit.p);
            let up = Vec3A::new(d.x, d.y, angle.sin()).normalize();
            assert!(scene.intersect(&hit.spawn(up)).is_none(), "angle {angle}: the reflected grazing ray re-hit the plane");
        }
    }
}

/// The dielectric stays finite and energy-conserving for indices from barely above 1 to 10, both sides,
/// at every angle including grazing.
#[test]
fn dielectric_extreme_iors() {
    for &ior in &[1.0001f32, 1.001, 1.33, 1.6, 2.42, 10.0] {
        let m = Material { name: "g".into(), model: Model::Dielectric { ior, ior_outside: 1.0 }, two_sided: true };
        let n = Vec3A::Z;
        for k in 0..=100 {
            let cos = (k as f32 / 100.0).max(1e-7);
            for side in [1.0f32, -1.0] {
                let wo = Vec3A::new((1.0 - cos * cos).sqrt(), 0.0, side * cos);
                let bsdf = Bsdf::new(&m, n, n, wo).unwrap();
                for mode in [Mode::Radiance, Mode::Importance] {
                    for u in [0.0f32, 0.25, 0.5, 0.75, 0.999_999] {
                        if let Some(s) = bsdf.sample(u, glam::Vec2::ZERO, mode) {
                            assert!(s.wi.is_finite() && (s.wi.length() - 1.0).abs() < 1e-4, "ior {ior} cos {cos}: wi {:?}", s.wi);
                            assert!(s.weight.is_finite() && s.weight.min_element() >= 0.0, "ior {ior}: weight {:?}", s.weight);
                            assert!(s.pdf_w > 0.0 && s.pdf_w <= 1.0);
                            if mode == Mode::Importance {
                                assert!(s.weight.max_element() <= 1.0 + 1e-4, "flux must not grow: {:?}", s.weight);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Non-finite or negative estimates never reach the film: they are counted instead.
#[test]
fn film_refuses_nan_and_inf() {
    let settings = Settings::default();
    let mut frame = Frame::new(4, 4);
    for_each_pixel(&settings, 0, &mut frame, |px, _| match px.x {
        0 => Vec3A::NAN,
        1 => Vec3A::new(1.0, f32::INFINITY, 0.0),
        2 => Vec3A::new(-1.0, 0.0, 0.0),
        _ => Vec3A::ONE,
    });
    assert_eq!(frame.rejected, 12);
    assert!(frame.pixels.iter().all(|p| p.is_finite()));
    let mut frame = Frame::new(4, 4);
    for_each_light_path(&settings, 0, 100, &mut frame, |i, _, splats| {
        splats.add((i % 16) as u32, if i % 2 == 0 { Vec3A::NAN } else { Vec3A::ONE });
    });
    assert_eq!(frame.rejected, 50);
    assert!(frame.pixels.iter().all(|p| p.is_finite()));
}

/// The reference box scaled by 1e-4 and 1e4 renders the same image: radiance does not depend on the
/// scene's unit, so any difference is a robustness failure (self-intersection or leaks).
#[test]
fn scale_invariant_render() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.toml")).unwrap();
    let scaled = |k: f64| -> String {
        // Scale every position-like array (camera position, positions, centres, radii).
        let mut out = String::new();
        for line in text.lines() {
            let l = if line.starts_with("position =") || line.starts_with("positions =") || line.starts_with("centre =") || line.starts_with("radius =") {
                let (key, val) = line.split_once('=').unwrap();
                let mut v = String::new();
                let mut num = String::new();
                for ch in val.chars().chain(std::iter::once(' ')) {
                    if ch.is_ascii_digit() || ch == '.' || ch == '-' || ch == 'e' {
                        num.push(ch);
                    } else {
                        if !num.is_empty() {
                            v += &format!("{:e}", num.parse::<f64>().unwrap() * k);
                            num.clear();
                        }
                        v.push(ch);
                    }
                }
                format!("{key}={v}")
            } else {
                line.to_string()
            };
            out += &l;
            out.push('\n');
        }
        out
    };
    let means: Vec<(f64, Vec3A)> = [1e-4, 1.0, 1e4]
        .iter()
        .map(|&k| {
            let mut s = cesta::load::load_str(&scaled(k), std::path::Path::new("scaled.toml")).unwrap();
            s.camera = s.camera.with_resolution(32, 32);
            let settings = Settings { seed: 5, ..Settings::default() };
            let a = cesta::chapters::find("pt").unwrap().with_defaults(&s, &settings);
            let (film, stats) = cesta::render::render(&s, a.as_ref(), &settings, cesta::render::Stop::Iterations(16), false, None);
            assert_eq!(stats.rejected, 0);
            (k, film.image().mean())
        })
        .collect();
    for (k, m) in &means[..] {
        let rel = ((*m - means[1].1).abs() / means[1].1).max_element();
        assert!(rel < 0.02, "scale {k}: mean {m} vs {} at scale 1", means[1].1);
    }
}
