//! The recorder (`src/record.rs`) keeps what the integrators did: its values are the ones the film
//! received, and its MIS weights are the ones a direct computation from the recorded vertices gives.

mod common;
use cesta::record::{self, Event, Join};
use cesta::render::{render_observed, Settings, Stop};
use common::*;

/// Renders `iterations` of `a` under the recorder, focused on `focus`: the film, its statistics and
/// the events.
fn recorded_render(scene: &cesta::scene::Scene, a: &dyn cesta::render::Algorithm, settings: &Settings, iterations: u32, focus: impl IntoIterator<Item = u64>) -> ((cesta::film::Film, cesta::render::RenderStats), Vec<(u64, Event)>) {
    record::recorded(focus, || render_observed(scene, a, settings, Stop::Iterations(iterations), false, None, &mut |_, _| {})).unwrap()
}

/// Every contribution the film received is recorded, at its pixel: summing the recorded values per
/// pixel gives the film, for every algorithm that records (one iteration, every item focused).
#[test]
fn recorded_contributions_add_up_to_the_film() {
    for (scene_name, algos) in [
        ("cornell-box.toml", &["pt", "lt", "bdpt", "bpm", "vcm"][..]),
        ("cornell-small-spheres-point.toml", &["pt", "bdpt", "vcm"][..]),
        ("cornell-small-spheres-background.toml", &["pt", "lt", "bdpt", "bpm", "vcm"][..]),
    ] {
        let scene = shipped(scene_name, Some((32, 24)));
        let settings = Settings { seed: 3, max_length: 8, ..Settings::default() };
        // A radius ten times the default, so that merges happen at this resolution.
        let wide = cesta::options::Options::new().with("merge-radius", 0.03);
        let n = (scene.camera.width * scene.camera.height) as usize;
        for algo in algos {
            let entry = cesta::chapters::find(algo).unwrap();
            let a = entry.build(&scene, &settings, &wide.restricted(entry.options)).unwrap();
            let ((film, stats), events) = recorded_render(&scene, a.as_ref(), &settings, 1, 0..4 * n as u64);
            assert_eq!(stats.rejected, 0);
            let mut sum = vec![glam::Vec3A::ZERO; n];
            let mut joins = 0;
            for (_, e) in &events {
                if let Event::Joined { value, pixel, .. } = e {
                    sum[*pixel as usize] += *value;
                    joins += 1;
                }
            }
            // Enough contributions for the comparison to mean something. (The fewest are light
            // tracing's under the background: only the paths through the box's open front reach
            // the camera, about one in eight of 768 here.)
            assert!(joins >= 64, "{scene_name}, {algo}: only {joins} contributions recorded");
            let img = film.image();
            for (i, (got, want)) in sum.iter().zip(&img.pixels).enumerate() {
                let tol = 1e-4 * want.max_element().max(1e-3);
                assert!((*got - *want).abs().max_element() <= tol, "{scene_name}, {algo}, pixel {i}: recorded {got}, film {want}");
            }
            let merges = events.iter().filter(|(_, e)| matches!(e, Event::Joined { join: Join::Merge, .. })).count();
            assert_eq!(merges > 0, *algo == "bpm" || (*algo == "vcm" && scene.info.specular), "{scene_name}, {algo}: {merges} merges");
        }
    }
}

/// The diagrams' recording (`record::recorded_focus_only`) traces the camera paths of the chosen
/// pixels only: their events are, bit for bit, the ones a full recording gives, for every
/// algorithm that records, while the film holds nothing from a camera path of another pixel.
#[test]
fn recording_only_the_focus_keeps_the_focused_events() {
    let scene = shipped("cornell-small-spheres-point.toml", Some((32, 24)));
    let settings = Settings { seed: 5, max_length: 8, ..Settings::default() };
    let wide = cesta::options::Options::new().with("merge-radius", 0.03);
    let focus = [3u64, 100, 377, 700];
    for algo in ["pt", "lt", "bdpt", "bpm", "vcm"] {
        let entry = cesta::chapters::find(algo).unwrap();
        let a = entry.build(&scene, &settings, &wide.restricted(entry.options)).unwrap();
        let render = || render_observed(&scene, a.as_ref(), &settings, Stop::Iterations(1), false, None, &mut |_, _| {});
        let ((full_film, _), full) = record::recorded(focus, render).unwrap();
        let ((film, _), only) = record::recorded_focus_only(focus, render).unwrap();
        assert!(full.len() >= 10, "{algo}: {} events", full.len());
        assert_eq!(format!("{full:?}"), format!("{only:?}"), "{algo}");
        let lit = |f: &cesta::film::Film| f.image().pixels.iter().filter(|p| p.max_element() > 0.0).count();
        if algo == "pt" {
            assert!(lit(&film) <= focus.len() && lit(&full_film) > 100, "{algo}: {} and {} pixels lit", lit(&film), lit(&full_film));
        }
    }
}

/// Recording does not disturb the render or get disturbed by others: with the recorder on, the
/// film is the one a plain two-thread render makes, bit for bit; the events recorded while other
/// threads render (on the global pool) are the events recorded alone.
#[test]
fn recording_is_invisible_and_private() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let scene = shipped("cornell-small-spheres-point.toml", Some((16, 16)));
    let settings = Settings { seed: 1, max_length: 6, ..Settings::default() };
    for algo in ["pt", "bdpt", "bpm", "vcm"] {
        let a = cesta::chapters::find(algo).unwrap().with_defaults(&scene, &settings);
        let plain = cesta::render::render_with_threads(&scene, a.as_ref(), &settings, Stop::Iterations(2), 2, false, None).0.image();
        let ((film, _), _) = recorded_render(&scene, a.as_ref(), &settings, 2, 0..256);
        assert_eq!(plain.pixels, film.image().pixels, "{algo}: recording changed the image");
    }
    let a = cesta::chapters::find("bdpt").unwrap().with_defaults(&scene, &settings);
    let record_alone = || recorded_render(&scene, a.as_ref(), &settings, 1, [5, 77]).1;
    let alone = format!("{:?}", record_alone());
    let busy = AtomicBool::new(true);
    let others = std::thread::scope(|s| {
        let other = s.spawn(|| {
            let mut renders = 0;
            let pt = cesta::chapters::find("pt").unwrap().with_defaults(&scene, &settings);
            while busy.load(Ordering::SeqCst) || renders == 0 {
                let _ = cesta::render::render(&scene, pt.as_ref(), &settings, Stop::Iterations(1), false, None);
                renders += 1;
            }
            renders
        });
        let together = format!("{:?}", record_alone());
        busy.store(false, Ordering::SeqCst);
        assert_eq!(alone, together, "another thread's render changed what was recorded");
        other.join().unwrap()
    });
    assert!(others > 0);
    assert!(alone.contains("Vertex") && alone.contains("LightStart") && alone.contains("Joined"));
}

/// A recorded path's vertices are the ones the integrator used: rebuilt from the record, the path's
/// MIS weights computed directly from its vertex densities (`chapters/03-bdpt/techniques.rs`, Veach
/// eq. 10.9) give the weight the renderer applied to every recorded BDPT contribution, and the
/// weights of each path's techniques sum to 1.
#[test]
fn recorded_bdpt_weights_are_the_direct_weights_of_the_recorded_vertices() {
    use cesta::chapters::techniques::{recorded_path, PathDensities};
    for (scene_name, heuristic) in [
        ("cornell-box.toml", cesta::sampling::Heuristic::Power),
        ("cornell-small-spheres-point.toml", cesta::sampling::Heuristic::Balance),
        ("cornell-large-mirror-ceiling.toml", cesta::sampling::Heuristic::Power),
    ] {
        let scene = shipped(scene_name, Some((24, 24)));
        let settings = Settings { seed: 9, max_length: 6, heuristic };
        let n = (scene.camera.width * scene.camera.height) as u64;
        let a = cesta::chapters::find("bdpt").unwrap().with_defaults(&scene, &settings);
        let (_, events) = recorded_render(&scene, a.as_ref(), &settings, 1, 0..n);
        let (mut checked, mut short) = (0, 0);
        let mut by_join = std::collections::BTreeMap::new();
        for item in 0..n {
            let mine: Vec<Event> = events.iter().filter(|(i, _)| *i == item).map(|(_, e)| *e).collect();
            for e in &mine {
                let Event::Joined { join, s, t, weight, .. } = *e else {
                    continue;
                };
                let path = recorded_path(&mine, e).unwrap_or_else(|| panic!("{scene_name}, pixel {item}: no path for ({s}, {t})"));
                assert_eq!(path.surf.len() + 1, (s + t - 1) as usize);
                // Corner paths with very short segments depend on the ray-origin offsets (as in
                // tests/ch03_mis.rs): not compared.
                let d = PathDensities { scene: &scene, path: &path, light_paths: n as f32 };
                let pts: Vec<glam::Vec3A> = path.surf.iter().map(|v| v.hit.p).collect();
                if pts.windows(2).any(|w| (w[1] - w[0]).length() < 1e-2) {
                    short += 1;
                    continue;
                }
                let w = d.weights(heuristic);
                let direct = w[s as usize];
                assert!(
                    (f64::from(weight) - direct).abs() < 2e-3 * direct.max(1e-2),
                    "{scene_name}, pixel {item}, {join:?} ({s}, {t}): recorded weight {weight}, direct {direct} (all {w:?})"
                );
                let sum: f64 = w.iter().sum();
                assert!((sum - 1.0).abs() < 1e-3, "weights sum to {sum}");
                checked += 1;
                *by_join.entry(format!("{join:?}")).or_insert(0) += 1;
            }
        }
        eprintln!("{scene_name}: {checked} recorded contributions checked ({short} corner paths skipped): {by_join:?}");
        assert!(checked > 1000 && short * 20 < checked, "{scene_name}: {checked} checked, {short} skipped");
        for j in ["LightSample", "Connection", "CameraSplat"] {
            assert!(by_join.get(j).copied().unwrap_or(0) > 100, "{scene_name}: too few {j} ({by_join:?})");
        }
        // Emitters are hit only where they have a surface (not with the point light).
        assert_eq!(by_join.contains_key("EmitterHit"), scene.info.has_hittable_lights(), "{by_join:?}");
    }
}

/// A recorded contribution re-evaluated from its vertices alone: for `pt` on the default box and
/// on the variant with the glossy floor,
/// every next-event and emitter-hit contribution through diffuse and glossy vertices is recomputed
/// as the product of f cos / (q p) along the recorded camera vertices (BSDFs evaluated from the
/// recorded positions and normals), times the last vertex's BSDF, the emitted radiance and the
/// geometry toward the recorded light point, over its density, times the MIS weight recomputed
/// from the two densities of that path (the power heuristic of Veach eq. 9.13: light sampling's
/// P_l p_A d²/|cos θ_l| against the BSDF's q p_ω). The recorded weight must be that weight, and the
/// value the one the film received.
#[test]
fn recorded_pt_contributions_re_evaluate_from_their_vertices() {
    use cesta::bsdf::{Bsdf, Mode};
    use cesta::light::Light;
    use glam::Vec3A;
    for name in ["cornell-box.toml", "cornell-large-mirror-ceiling.toml"] {
        let scene = shipped(name, Some((32, 24)));
        let settings = Settings { seed: 5, max_length: 8, ..Settings::default() };
        let n = (scene.camera.width * scene.camera.height) as u64;
        let a = cesta::chapters::find("pt").unwrap().with_defaults(&scene, &settings);
        let (_, events) = recorded_render(&scene, a.as_ref(), &settings, 1, 0..n);
        let bsdf_at = |hit: &cesta::scene::Intersection, toward: Vec3A| Bsdf::new(&scene.materials[hit.material as usize], hit.ng, hit.ns, (toward - hit.p).normalize());
        let (mut checked, mut skipped) = (0, 0);
        for item in 0..n {
            let mine: Vec<&Event> = events.iter().filter(|(i, _)| *i == item).map(|(_, e)| e).collect();
            let mut camera: Vec<(cesta::scene::Intersection, bool)> = Vec::new();
            for e in mine {
                match e {
                    Event::Vertex { hit, delta, .. } => camera.push((*hit, *delta)),
                    Event::Joined { join, t, end, weight, value, .. } => {
                        let end = end.expect("pt's joins end on a light");
                        let Light::Triangle { .. } = scene.lights[end.light as usize] else {
                            continue;
                        };
                        // The camera vertices z_1 … z_{t−1} (for an emitter hit the last is on the light).
                        let used = &camera[..(*t as usize - 1)];
                        let scattering = if *join == Join::EmitterHit { &used[..used.len() - 1] } else { used };
                        let mut points: Vec<Vec3A> = vec![scene.camera.position];
                        points.extend(used.iter().map(|(h, _)| h.p));
                        if *join == Join::LightSample {
                            points.push(end.point);
                        }
                        if scattering.iter().any(|(_, d)| *d) || points.windows(2).any(|w| (w[1] - w[0]).length() < 1e-2) {
                            skipped += 1;
                            continue;
                        }
                        // f cos / (q p) at every vertex that scattered toward the next one.
                        let mut beta = Vec3A::ONE;
                        let bounces = if *join == Join::LightSample { scattering.len() - 1 } else { scattering.len() };
                        for j in 0..bounces {
                            let b = bsdf_at(&scattering[j].0, points[j]).expect("front side");
                            let e = b.eval((points[j + 2] - points[j + 1]).normalize(), Mode::Radiance);
                            beta *= e.f_cos / (b.continuation() * e.pdf_w);
                        }
                        let light = &scene.lights[end.light as usize];
                        // The power heuristic, written out: p² / (p² + p_other²).
                        let power = |p: f32, other: f32| p * p / (p * p + other * other);
                        // Light sampling's density of reaching `end` from `x`, in solid angle at `x`.
                        let light_pdf_w = |x: Vec3A| {
                            let v = end.point - x;
                            end.pick * light.pdf_a() * v.length_squared() / end.normal.dot(v.normalize()).abs()
                        };
                        let (unweighted, direct) = if *join == Join::LightSample {
                            let (x, prev) = (scattering.last().unwrap().0, points[points.len() - 3]);
                            let v = end.point - x.p;
                            let d2 = v.length_squared();
                            let dir = v / d2.sqrt();
                            let b = bsdf_at(&x, prev).expect("front side");
                            let e = b.eval(dir, Mode::Radiance);
                            let value = beta * e.f_cos * light.emitted(end.normal, -dir) * (end.normal.dot(dir).abs() / (d2 * end.pick * light.pdf_a()));
                            (value, power(light_pdf_w(x.p), b.continuation() * e.pdf_w))
                        } else {
                            let prev = points[points.len() - 2];
                            let value = beta * light.emitted(end.normal, (prev - end.point).normalize());
                            // Seen straight from the camera, only this technique could find it.
                            let w = if let Some((x, _)) = scattering.last() {
                                let b = bsdf_at(x, points[points.len() - 3]).expect("front side");
                                power(b.continuation() * b.eval((end.point - x.p).normalize(), Mode::Radiance).pdf_w, light_pdf_w(x.p))
                            } else {
                                1.0
                            };
                            (value, w)
                        };
                        // Relative to the smaller of w and 1 − w: a weight near one is checked by its complement.
                        assert!((direct - *weight).abs() <= 2e-3 * direct.min(1.0 - direct) + 1e-6, "pixel {item}, {join:?} t = {t}: recorded MIS weight {weight}, from the densities {direct}");
                        let expected = unweighted * direct;
                        let tol = 2e-3 * expected.max_element().max(1e-6);
                        assert!((expected - *value).abs().max_element() <= tol, "pixel {item}, {join:?} t = {t}: re-evaluated {expected}, recorded {value}");
                        checked += 1;
                    }
                    Event::LightStart(_) => {}
                }
            }
        }
        eprintln!("{name}: {checked} pt contributions re-evaluated from their vertices ({skipped} through specular vertices or corners skipped)");
        assert!(checked > 500 && skipped < checked, "{name}: {checked} checked, {skipped} skipped");
    }
}
