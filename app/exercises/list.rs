//! The twenty exercises, two per chapter, in course order: what each asks, its flat adapters (the
//! student's function and the chapter's own), the inputs taken from the real scenes, and the known
//! mistakes with how each shows in a failing case.

use super::{first_hits, n3, scaled, scene, v3, Check, Exercise, Mistake};
use crate::bsdf::Mode;
use crate::math::unit;
use crate::chapters;
use crate::chapters::subpath::{MisContext, SubpathMis};
use crate::exercises as ex;
use crate::sampling::Heuristic;
use crate::scene::Scene;
use glam::{Vec2, Vec3A};
use std::f64::consts::PI;

fn heuristic(x: f64) -> Heuristic {
    if x > 0.5 { Heuristic::Power } else { Heuristic::Balance }
}

fn f(x: f64) -> f32 {
    x as f32
}

fn one(x: f32) -> Vec<f64> {
    vec![f64::from(x)]
}

fn three(v: Vec3A) -> Vec<f64> {
    n3(v).to_vec()
}

fn mis_flat(m: SubpathMis) -> [f64; 3] {
    [f64::from(m.d_vcm), f64::from(m.d_vc), f64::from(m.d_vm)]
}

fn mis_of(x: &[f64]) -> SubpathMis {
    SubpathMis { d_vcm: f(x[0]), d_vc: f(x[1]), d_vm: f(x[2]) }
}

/// One real subpath state: the heuristic, the MIS sums on arrival, the forward and reverse
/// densities, |cos| out, whether the vertex is specular, and (vm_weight, vc_weight).
type SubpathState = (Heuristic, SubpathMis, f32, f32, f32, bool, f32, f32);

/// A deterministic stream of numbers in [0, 1) for the generators (a Weyl sequence).
fn weyl(i: usize, k: u32) -> f32 {
    ((i as f64 + 0.5) * (0.618_033_988_75 + f64::from(k) * 0.414_213_562_37)).fract() as f32
}

/// The default Cornell box, small.
fn cornell() -> Scene {
    scene("cornell-box.toml", 64)
}

/// VCM's constants for a scene (merging radius 0.003 of the scene's, one light path per pixel):
/// (vm_weight, vc_weight) for the heuristic.
fn vcm_constants(s: &Scene, h: Heuristic) -> (f32, f32) {
    let r = 0.003 * s.bound_radius;
    let eta = std::f32::consts::PI * r * r * (512.0 * 512.0);
    (h.mis(eta), h.mis(1.0 / eta))
}

/// Real subpath states: camera subpaths through the Cornell boxes, three bounces each, at every
/// vertex (MIS sums on arrival, forward and reverse densities with roulette, |cos| out, delta),
/// with VCM's constants or BDPT's.
fn subpath_states() -> Vec<SubpathState> {
    let mut out = Vec::new();
    for (si, name) in ["cornell-box.toml", "cornell-small-spheres-point.toml", "cornell-large-mirror-ceiling.toml"].iter().enumerate() {
        let s = scene(name, 64);
        for (hi, h) in [Heuristic::Power, Heuristic::Balance].into_iter().enumerate() {
            let (vm, vc) = if (si + hi) % 2 == 0 { vcm_constants(&s, h) } else { (0.0, 0.0) };
            let ctx = MisContext { heuristic: h, light_paths: 64.0 * 64.0, vm_weight: vm, vc_weight: vc };
            for i in 0..12 {
                let raster = Vec2::new(weyl(i, 1) * 64.0, weyl(i, 2) * 64.0);
                let dir = s.camera.direction(raster);
                let mut m = ctx.camera_start(chapters::lt::camera_importance(s.camera.plane_distance, dir.dot(s.camera.forward)));
                let mut ray = crate::geometry::Ray::new(s.camera.position, dir);
                let mut prev = s.camera.position;
                for b in 0..3 {
                    let Some(hit) = s.intersect(&ray) else { break };
                    ctx.arrive(&mut m, Some((hit.p - prev).length_squared()), hit.wo.dot(hit.ng).abs());
                    let Some(bsdf) = s.bsdf(&hit) else { break };
                    let q = bsdf.continuation();
                    let Some(bs) = bsdf.sample(weyl(i, 3 + b), Vec2::new(weyl(i, 7 + b), weyl(i, 11 + b)), Mode::Radiance) else { break };
                    out.push((h, m, q * bs.pdf_w, q * bs.pdf_rev_w, bs.wi.dot(hit.ng).abs(), bs.delta, vm, vc));
                    ctx.scatter(&mut m, q * bs.pdf_w, q * bs.pdf_rev_w, bs.wi.dot(hit.ng).abs(), bs.delta);
                    prev = hit.p;
                    ray = hit.spawn(bs.wi);
                }
            }
        }
    }
    out
}

/// Next-event samples at the first diffuse or glossy hits of the Cornell box: (light pdf with the
/// selection, BSDF pdf with roulette, area pdf, d², |cos| at the light, f·cos, the light's value).
fn light_samples(s: &Scene) -> Vec<(f32, f32, f32, f32, f32, Vec3A, Vec3A)> {
    let mut out = Vec::new();
    for (i, hit) in first_hits(s, 14).iter().enumerate() {
        let bsdf = s.bsdf(hit).expect("a non-specular hit");
        let (li, pmf) = s.light_distribution.sample(weyl(i, 1));
        let Some(ls) = s.lights[li].sample_li(hit.p, Vec2::new(weyl(i, 2), weyl(i, 3))) else { continue };
        let e = bsdf.eval(ls.wi, Mode::Radiance);
        if ls.delta || !(e.pdf_w > 0.0) {
            continue;
        }
        out.push((pmf * ls.pdf_w, bsdf.continuation() * e.pdf_w, ls.pdf_a, ls.distance * ls.distance, ls.cos_light, e.f_cos, ls.value));
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Mistake tests
// ---------------------------------------------------------------------------------------------

fn is_half(_: &[f64], g: &[f64], _: &[f64]) -> bool {
    g.iter().all(|w| (w - 0.5).abs() < 1e-4)
}

/// Roulette with survival probability min(1, `q`), the comparison reversed if `reversed`: what a
/// student who chose q so (or compared so) gets.
/// The survival probability q = min(1, largest channel of the weight) of a roulette input (flux,
/// weight).
fn survival(x: &[f64]) -> f64 {
    x[3].max(x[4]).max(x[5]).min(1.0)
}

/// |a − b| ≤ `tol`.
fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

const INVERSE_PI: &str = "a missing or extra 1/π (the result is off by a factor π)";
const CHANGE_OF_MEASURE: &str = "a density in the wrong measure: converting between area and solid angle needs d² / |cos θ| (area → solid angle), not its inverse";

pub static EXERCISES: [Exercise; 20] = [
    // ----------------------------------------------------------------------------- chapter 1
    Exercise {
        id: "ch01-mis-weight",
        chapter: 1,
        title: "the MIS weight of next-event estimation against BSDF sampling",
        file: "exercises/ch01_mis_weight.rs",
        uses: "use crate::sampling::Heuristic;",
        doc: "The MIS weight of a path sample made by a technique of density `pdf`, against the one other\ntechnique (density `other`) that could have made the same path, one sample from each: the\nbalance heuristic p / (p + q), or the power heuristic (β = 2) p² / (p² + q²). Path tracing calls\nit for a light sample (pdf = the light's density, other = the BSDF's) and for a BSDF-sampled\nray that hits a light (the other way round). Both densities are in solid angle.",
        signature: "pub fn mis_weight(heuristic: Heuristic, pdf: f32, other: f32) -> f32",
        formula: "w_i = p_i^β / Σ_j p_j^β (Veach 1997, eq. 9.13), β = 1 (balance) or 2 (power)",
        hints: &[
            "`heuristic` is `Heuristic::Balance` or `Heuristic::Power`: match on it.",
            "The two weights of a path, w(p, q) and w(q, p), must add up to one.",
            "Power: square both densities first, then divide as the balance heuristic does.",
        ],
        algo: "pt",
        inputs: "light and BSDF densities of next-event estimation at the first hits in cornell-box.toml, both heuristics",
        input_names: &["heuristic (0 balance, 1 power)", "pdf", "other"],
        output_names: &["weight"],
        check: Check::Cases { relative: 1e-5, absolute: 1e-7 },
        partner: Some(|x| vec![x[0], x[2], x[1]]),
        student: |x| one(ex::ch01_mis_weight::mis_weight(heuristic(x[0]), f(x[1]), f(x[2]))),
        reference: |x| one(chapters::pt::mis_weight(heuristic(x[0]), f(x[1]), f(x[2]))),
        generate: || {
            let mut out = Vec::new();
            for (pl, pb, ..) in light_samples(&cornell()) {
                for h in [0.0, 1.0] {
                    out.push(vec![h, f64::from(pl), f64::from(pb)]);
                    out.push(vec![h, f64::from(pb), f64::from(pl)]);
                }
            }
            out
        },
        mistakes: &[
            Mistake { hint: "MIS weights fixed at 0.5: they must depend on the densities", test: is_half },
            Mistake { hint: "the weight of the other technique (pdf and other swapped)", test: |_, g, e| (g[0] - (1.0 - e[0])).abs() < 1e-4 },
            Mistake {
                hint: "the balance heuristic where the power heuristic is asked (or the other way round)",
                test: |x, g, _| {
                    let (p, q) = (x[1], x[2]);
                    let other = if x[0] > 0.5 { p / (p + q) } else { p * p / (p * p + q * q) };
                    (g[0] - other).abs() < 1e-4
                },
            },
        ],
    },
    Exercise {
        id: "ch01-light-pdf",
        chapter: 1,
        title: "the change of measure of a light sample: area to solid angle",
        file: "exercises/ch01_light_pdf.rs",
        uses: "",
        doc: "The solid-angle density, at a receiver, of a point sampled on an area light with area\ndensity `pdf_a`, the point `dist2` = d² away and seen there at |cos θ_l| = `cos_light` to the\nlight's normal. Next-event estimation needs it to divide the light's radiance by, and to weigh\nits sample against BSDF sampling (whose density is in solid angle).",
        signature: "pub fn solid_angle_pdf(pdf_a: f32, dist2: f32, cos_light: f32) -> f32",
        formula: "dω = |cos θ_l| dA / d², so p_ω = p_A · d² / |cos θ_l| (Veach 1997, eq. 8.10)",
        hints: &[
            "A small patch dA of the light seen from the receiver subtends the solid angle dω = |cos θ_l| dA / d².",
            "Densities transform inversely to the measures: p_ω dω = p_A dA.",
        ],
        algo: "pt",
        inputs: "light samples of next-event estimation at the first hits in cornell-box.toml",
        input_names: &["pdf_a", "dist2", "cos_light"],
        output_names: &["pdf_w"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| one(ex::ch01_light_pdf::solid_angle_pdf(f(x[0]), f(x[1]), f(x[2]))),
        reference: |x| one(chapters::pt::solid_angle_pdf(f(x[0]), f(x[1]), f(x[2]))),
        generate: || light_samples(&cornell()).into_iter().map(|(_, _, pa, d2, c, ..)| vec![f64::from(pa), f64::from(d2), f64::from(c)]).collect(),
        mistakes: &[
            Mistake { hint: "a missing cosine: divide by |cos θ_l| at the light", test: |x, g, e| scaled(g, e, x[2]) },
            Mistake { hint: "d instead of d²: dist2 is already the squared distance", test: |x, g, e| scaled(g, e, 1.0 / x[1].sqrt()) || scaled(g, e, x[1]) },
            Mistake { hint: CHANGE_OF_MEASURE, test: |x, g, e| scaled(g, e, x[2] * x[2] / (x[1] * x[1])) },
        ],
    },
    // ----------------------------------------------------------------------------- chapter 2
    Exercise {
        id: "ch02-camera-importance",
        chapter: 2,
        title: "the pinhole camera's importance",
        file: "exercises/ch02_camera_importance.rs",
        uses: "",
        doc: "The pinhole camera's importance for a direction at cos θ = `cos` to its view direction,\nas a density per unit of image area (pixels) turned into solid angle: the image plane lies\n`plane_distance` = d pixels in front of the pinhole. A light vertex seen in that direction\nadds to the pixel it projects to in proportion to this.",
        signature: "pub fn camera_importance(plane_distance: f32, cos: f32) -> f32",
        formula: "W_e = d² / cos³ θ per unit image area (a pixel at angle θ subtends cos³ θ / d²; Veach 1997, §10.2)",
        hints: &[
            "The image plane's point at angle θ is d / cos θ from the pinhole.",
            "A patch of the image plane of area A there is seen at angle θ to its normal: it subtends A cos θ / (d / cos θ)².",
            "The importance is the inverse of that solid angle per unit area.",
        ],
        algo: "lt",
        inputs: "the directions through a grid of pixels of cornell-box.toml's camera",
        input_names: &["plane_distance", "cos"],
        output_names: &["importance"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| one(ex::ch02_camera_importance::camera_importance(f(x[0]), f(x[1]))),
        reference: |x| one(chapters::lt::camera_importance(f(x[0]), f(x[1]))),
        generate: || {
            let s = scene("cornell-box.toml", 512);
            (0..100).map(|i| {
                let dir = s.camera.direction(Vec2::new(weyl(i, 1) * 512.0, weyl(i, 2) * 512.0));
                vec![f64::from(s.camera.plane_distance), f64::from(dir.dot(s.camera.forward))]
            }).collect()
        },
        mistakes: &[
            Mistake { hint: "cos² θ instead of cos³ θ: one cosine for the tilt of the image plane, two for the distance d / cos θ squared", test: |x, g, e| scaled(g, e, x[1]) },
            Mistake { hint: "a missing d²: the image plane's distance squared", test: |x, g, e| scaled(g, e, 1.0 / (x[0] * x[0])) },
            Mistake { hint: "the solid angle instead of its inverse: importance is the density, d² / cos³ θ", test: |x, g, e| scaled(g, e, (x[1].powi(3) / (x[0] * x[0])).powi(2)) },
        ],
    },
    Exercise {
        id: "ch02-splat",
        chapter: 2,
        title: "a light vertex splatted onto the image",
        file: "exercises/ch02_splat.rs",
        uses: "use glam::Vec3A;",
        doc: "What one vertex of a light path adds to the pixel it projects to (the (s, 1) technique):\n`beta` is the light path's throughput up to the vertex (its flux), `f_cos` the BSDF toward\nthe camera times |cos θ| there, `importance` the camera's importance for that direction\n(exercise ch02-camera-importance), `distance` from the vertex to the pinhole, and `paths` the\nnumber of light paths traced in the iteration (each path adds its share).",
        signature: "pub fn splat(beta: Vec3A, f_cos: Vec3A, importance: f32, distance: f32, paths: f32) -> Vec3A",
        formula: "ΔI = β · f_r |cos θ_x| · W_e / (‖x − c‖² · N) (the connection to the camera of Veach 1997, §10.2, with G's camera cosine in W_e)",
        hints: &[
            "Connecting to the camera is a connection: it carries the geometry term, with the camera's cosine already inside the importance.",
            "What is left of G = cos θ_x cos θ_c / d² is cos θ_x (in f_cos) and 1 / d².",
            "Every light path of the iteration splats; the image is their average.",
        ],
        algo: "lt",
        inputs: "vertices on the first hits of cornell-box.toml seen by its camera, with light-path throughputs and BSDF values",
        input_names: &["beta.r", "beta.g", "beta.b", "f_cos.r", "f_cos.g", "f_cos.b", "importance", "distance", "paths"],
        output_names: &["r", "g", "b"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| three(ex::ch02_splat::splat(v3(&x[0..3]), v3(&x[3..6]), f(x[6]), f(x[7]), f(x[8]))),
        reference: |x| three(chapters::lt::splat(v3(&x[0..3]), v3(&x[3..6]), f(x[6]), f(x[7]), f(x[8]))),
        generate: || {
            let s = cornell();
            let mut out = Vec::new();
            for (i, hit) in first_hits(&s, 12).iter().enumerate() {
                let Some(pr) = s.camera.project(hit.p) else { continue };
                let bsdf = s.bsdf(hit).expect("non-specular");
                let e = bsdf.eval(pr.to_camera, Mode::Importance);
                let beta = Vec3A::new(1.0 + weyl(i, 1), 0.5 + weyl(i, 2), 2.0 * weyl(i, 3)) * 10.0;
                out.push([n3(beta).as_slice(), n3(e.f_cos).as_slice(), &[f64::from(chapters::lt::camera_importance(s.camera.plane_distance, pr.cos)), f64::from(pr.distance), 4096.0]].concat());
            }
            out
        },
        mistakes: &[
            Mistake { hint: "a missing 1 / N: every light path of the iteration adds its share, divided by their number", test: |x, g, e| scaled(g, e, x[8]) },
            Mistake { hint: "d instead of d² (or no distance at all): the geometry term falls with the squared distance", test: |x, g, e| scaled(g, e, x[7]) || scaled(g, e, x[7] * x[7]) },
            Mistake { hint: "the camera's importance left out (or divided by)", test: |x, g, e| scaled(g, e, 1.0 / x[6]) || scaled(g, e, 1.0 / (x[6] * x[6])) },
        ],
    },
    // ----------------------------------------------------------------------------- chapter 3
    Exercise {
        id: "ch03-connection",
        chapter: 3,
        title: "a connection between a light vertex and a camera vertex",
        file: "exercises/ch03_connection.rs",
        uses: "use glam::Vec3A;",
        doc: "What joining light vertex y (throughput `light_beta`) to camera vertex z, `dist2` = d² apart,\nadds before the camera subpath's throughput: both BSDFs toward each other, each already\nmultiplied by its |cos θ| (`camera_f_cos` at z, `light_f_cos` at y), the rest of the geometry\nterm, and the technique's MIS weight `weight`. (The shadow ray is the caller's.)",
        signature: "pub fn connection(light_beta: Vec3A, camera_f_cos: Vec3A, light_f_cos: Vec3A, dist2: f32, weight: f32) -> Vec3A",
        formula: "C = β_y · f_z |cos θ_z| · f_y |cos θ_y| / d² · w, the geometry term G = cos θ_z cos θ_y / d² (Veach 1997, eq. 10.8)",
        hints: &[
            "The geometry term G(y ↔ z) = |cos θ_y| |cos θ_z| / ‖y − z‖²; its cosines are already in the two f_cos.",
            "Both BSDFs count: the light's at y toward z, the camera's at z toward y.",
        ],
        algo: "bdpt",
        inputs: "pairs of first hits in cornell-box.toml, with both BSDFs evaluated toward each other",
        input_names: &["beta.r", "beta.g", "beta.b", "f_z.r", "f_z.g", "f_z.b", "f_y.r", "f_y.g", "f_y.b", "dist2", "weight"],
        output_names: &["r", "g", "b"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| three(ex::ch03_connection::connection(v3(&x[0..3]), v3(&x[3..6]), v3(&x[6..9]), f(x[9]), f(x[10]))),
        reference: |x| three(chapters::bdpt::connection(v3(&x[0..3]), v3(&x[3..6]), v3(&x[6..9]), f(x[9]), f(x[10]))),
        generate: || {
            let s = cornell();
            let hits = first_hits(&s, 10);
            let mut out = Vec::new();
            for i in 0..hits.len().saturating_sub(1) {
                let (z, y) = (&hits[i], &hits[(i * 7 + 3) % hits.len()]);
                let v = y.p - z.p;
                let d2 = v.length_squared();
                if !(d2 > 1e-6) {
                    continue;
                }
                let dir = v / d2.sqrt();
                let (bz, by) = (s.bsdf(z).expect("non-specular"), s.bsdf(y).expect("non-specular"));
                let (ez, ey) = (bz.eval(dir, Mode::Radiance), by.eval(-dir, Mode::Importance));
                let beta = Vec3A::new(3.0 * weyl(i, 1), 2.0 * weyl(i, 2) + 0.1, weyl(i, 3) + 0.2);
                out.push([n3(beta).as_slice(), n3(ez.f_cos).as_slice(), n3(ey.f_cos).as_slice(), &[f64::from(d2), f64::from(0.05 + 0.9 * weyl(i, 4))]].concat());
            }
            out
        },
        mistakes: &[
            Mistake { hint: "a missing 1 / d²: the geometry term falls with the squared distance", test: |x, g, e| scaled(g, e, x[9]) },
            Mistake { hint: "d instead of d²: `dist2` is already squared", test: |x, g, e| scaled(g, e, x[9].sqrt()) || scaled(g, e, 1.0 / x[9]) },
            Mistake { hint: "the MIS weight left out", test: |x, g, e| scaled(g, e, 1.0 / x[10]) },
            Mistake {
                hint: "one of the two BSDFs left out: both the camera vertex's and the light vertex's count",
                test: |x, g, e| (0..3).all(|c| x[3 + c] <= 0.0 || (g[c] - e[c] / x[3 + c]).abs() <= 1e-3 * g[c].abs() + 1e-12) || (0..3).all(|c| x[6 + c] <= 0.0 || (g[c] - e[c] / x[6 + c]).abs() <= 1e-3 * g[c].abs() + 1e-12),
            },
        ],
    },
    Exercise {
        id: "ch03-mis-scatter",
        chapter: 3,
        title: "the recursive MIS quantities after a bounce",
        file: "exercises/ch03_mis_scatter.rs",
        uses: "use crate::chapters::subpath::SubpathMis;\nuse crate::sampling::Heuristic;",
        doc: "The MIS sums `m` (d_vcm, d_vc, d_vm) of a subpath after it scatters at its vertex: `pdf_w` is\nthe density of the direction sampled, `pdf_rev_w` of the reverse direction (both with the\nRussian-roulette survival probability), `cos_out` = |cos θ| of the new direction to the\ngeometric normal, `delta` whether the vertex is specular. `vm_weight` = Mis(η_VCM) and\n`vc_weight` = Mis(1/η_VCM) (both 0 in BDPT). Every density enters as Mis(x) = x^β:\n`heuristic.mis(x)`.",
        signature: "#[allow(clippy::too_many_arguments)]\npub fn scatter_mis(heuristic: Heuristic, m: SubpathMis, pdf_w: f32, pdf_rev_w: f32, cos_out: f32, delta: bool, vm_weight: f32, vc_weight: f32) -> SubpathMis",
        formula: "d_vc' = Mis(cos/p) (d_vc Mis(p_rev) + d_vcm + vm_weight), d_vm' = Mis(cos/p) (d_vm Mis(p_rev) + d_vcm vc_weight + 1), d_vcm' = Mis(1/p); specular: d_vcm' = 0, d_vc and d_vm times Mis(cos/p) Mis(p_rev) (Georgiev 2012, tech. rep. (34)–(36), (53)–(55))",
        hints: &[
            "Compute the new d_vc and d_vm from the old d_vcm before you overwrite d_vcm.",
            "A specular vertex cannot be connected to or merged at: its d_vcm becomes 0, and the other two are only carried over.",
            "Every density and every ratio of densities enters raised to β: use `heuristic.mis(...)`.",
        ],
        algo: "bdpt",
        inputs: "camera subpaths through three Cornell boxes, three bounces each, BDPT's and VCM's constants",
        input_names: &["heuristic", "d_vcm", "d_vc", "d_vm", "pdf_w", "pdf_rev_w", "cos_out", "delta", "vm_weight", "vc_weight"],
        output_names: &["d_vcm", "d_vc", "d_vm"],
        check: Check::Cases { relative: 1e-4, absolute: 1e-30 },
        partner: None,
        student: |x| mis_flat(ex::ch03_mis_scatter::scatter_mis(heuristic(x[0]), mis_of(&x[1..4]), f(x[4]), f(x[5]), f(x[6]), x[7] > 0.5, f(x[8]), f(x[9]))).to_vec(),
        reference: |x| mis_flat(chapters::subpath::scatter_mis(heuristic(x[0]), mis_of(&x[1..4]), f(x[4]), f(x[5]), f(x[6]), x[7] > 0.5, f(x[8]), f(x[9]))).to_vec(),
        generate: || {
            subpath_states()
                .into_iter()
                .map(|(h, m, p, r, c, d, vm, vc)| [&[f64::from(u8::from(h == Heuristic::Power))][..], &mis_flat(m), &[f64::from(p), f64::from(r), f64::from(c), f64::from(u8::from(d)), f64::from(vm), f64::from(vc)]].concat())
                .collect()
        },
        mistakes: &[
            Mistake {
                hint: "d_vcm' is Mis(1/p_ω): the density of the direction sampled, inverted and raised to β",
                test: |x, g, e| x[7] < 0.5 && (g[0] - e[0]).abs() > 1e-4 * e[0].abs() && (g[1] - e[1]).abs() <= 1e-4 * e[1].abs() + 1e-30,
            },
            Mistake {
                hint: "d_vcm overwritten before d_vc and d_vm were computed from it",
                test: |x, g, e| x[7] < 0.5 && (g[0] - e[0]).abs() <= 1e-4 * e[0].abs() && (g[1] - e[1]).abs() > 1e-4 * e[1].abs() + 1e-30,
            },
            Mistake {
                hint: "the heuristic's power left out: with the power heuristic every density enters squared (`heuristic.mis`)",
                test: |x, g, e| x[0] > 0.5 && x[7] < 0.5 && (g[0] - e[0].sqrt()).abs() <= 1e-3 * e[0].sqrt(),
            },
            Mistake { hint: "a specular vertex: d_vcm' = 0, and d_vc, d_vm are only multiplied by Mis(cos/p) Mis(p_rev)", test: |x, g, e| x[7] > 0.5 && (g[0] != 0.0 || (g[1] - e[1]).abs() > 1e-4 * e[1].abs()) },
        ],
    },
    // ----------------------------------------------------------------------------- chapter 4
    Exercise {
        id: "ch04-choose-light",
        chapter: 4,
        title: "emission: a light chosen in proportion to its power",
        file: "exercises/ch04_choose_light.rs",
        uses: "",
        doc: "Choose a light for a photon with probability proportional to its power: `powers[i]` is the\npower of light i (not normalised), `u` a uniform random number in [0, 1). Return the light's\nindex and the probability with which it was chosen. With this choice all photons of a scene\ncarry the same flux. (Any way of turning `u` into the choice is right if the probabilities\nare.)",
        signature: "pub fn choose_light(powers: &[f32], u: f32) -> (usize, f32)",
        formula: "P_i = Φ_i / Σ_j Φ_j; choose i with P_{i−1} ≤ u · 1 < P_i, P_i the running sums (lecture §2, photon emission)",
        hints: &[
            "Normalise the powers so that they sum to one: those are the probabilities.",
            "Walk through the lights adding their probabilities until the sum passes u.",
            "Rounding may leave u above the last sum: choose the last light with a non-zero power then.",
        ],
        algo: "pm",
        inputs: "the lights of every shipped scene, chosen by power",
        input_names: &["u", "power 0", "…"],
        output_names: &["light", "probability"],
        check: Check::Frequencies { draws: 20_000 },
        partner: None,
        student: |x| {
            let p: Vec<f32> = x[1..].iter().map(|&v| v as f32).collect();
            let (i, pmf) = ex::ch04_choose_light::choose_light(&p, x[0] as f32);
            vec![i as f64, f64::from(pmf)]
        },
        reference: |x| {
            let p: Vec<f32> = x[1..].iter().map(|&v| v as f32).collect();
            let (i, pmf) = chapters::photons::choose_light(&p, x[0] as f32);
            vec![i as f64, f64::from(pmf)]
        },
        generate: || {
            let mut out = Vec::new();
            for name in ["cornell-box.toml", "cornell-small-spheres-sun.toml", "cornell-small-spheres-background.toml", "cornell-large-mirror-ceiling.toml", "pool-caustic.toml", "furnace.toml"] {
                let s = scene(name, 16);
                let powers: Vec<f64> = (0..s.lights.len()).map(|i| f64::from(s.light_pmf(i as u32))).collect();
                if !out.contains(&powers) {
                    out.push(powers);
                }
            }
            // Uneven sets, as scenes with bright and dim lights (and a black one) have them.
            for set in [vec![5.0, 0.5, 0.25, 3.0, 0.0, 1.25], vec![1.0, 1.0], vec![1.0, 2.0, 3.0, 4.0], vec![0.01, 10.0], vec![7.0, 0.0, 0.0, 1.0]] {
                out.push(set);
            }
            out
        },
        mistakes: &[
            Mistake { hint: "the probability returned is not normalised: divide each power by their sum", test: |_, g, e| g.len() == 2 && e.len() == 2 && (g[1] - e[1]).abs() > 1e-5 && g[1] > 1.0 },
            Mistake { hint: "a uniform choice (probability 1/n): the lecture chooses in proportion to power, so that every photon carries the same flux", test: |x, g, _| (g[1] - 1.0 / (x.len() - 1) as f64).abs() < 1e-6 },
        ],
    },
    Exercise {
        id: "ch04-roulette",
        chapter: 4,
        title: "photon tracing: Russian roulette that keeps the flux",
        file: "exercises/ch04_roulette.rs",
        uses: "use glam::Vec3A;",
        doc: "After a bounce whose f·|cos θ|/p is `weight`, decide whether the photon of flux `flux` survives:\nwith probability q = min(1, the largest channel of `weight`), drawing the random number with\n`draw()` (uniform in [0, 1); draw it only when q < 1, and at most once). Return the flux it\ncarries on, or `None` if it is absorbed. Unbiased — on average the photon carries on\n`flux` · `weight` — and a surviving photon keeps (in its largest channel) the flux it had.",
        signature: "pub fn roulette(flux: Vec3A, weight: Vec3A, draw: impl FnOnce() -> f32) -> Option<Vec3A>",
        formula: "q = min(1, max_c (f|cos θ|/p)_c); survive with probability q, Φ' = Φ · (f|cos θ|/p) / q (Jensen 2001, §5.2)",
        hints: &[
            "Dividing by the survival probability keeps the estimate unbiased.",
            "With q equal to the largest channel of the weight, that channel of weight / q is exactly 1.",
            "q ≤ 0 (a black surface): the photon is absorbed, no random number needed.",
        ],
        algo: "pm",
        inputs: "BSDF samples in importance mode at the first hits of cornell-box.toml, with photon fluxes",
        input_names: &["u", "flux.r", "flux.g", "flux.b", "weight.r", "weight.g", "weight.b"],
        output_names: &["survived", "flux.r", "flux.g", "flux.b"],
        check: Check::Means { draws: 20_000 },
        partner: None,
        student: |x| match ex::ch04_roulette::roulette(v3(&x[1..4]), v3(&x[4..7]), || x[0] as f32) {
            Some(v) => [&[1.0][..], &n3(v)].concat(),
            None => vec![0.0, 0.0, 0.0, 0.0],
        },
        reference: |x| match chapters::photons::roulette(v3(&x[1..4]), v3(&x[4..7]), || x[0] as f32) {
            Some(v) => [&[1.0][..], &n3(v)].concat(),
            None => vec![0.0, 0.0, 0.0, 0.0],
        },
        generate: || {
            let s = cornell();
            let mut out = Vec::new();
            for (i, hit) in first_hits(&s, 12).iter().enumerate() {
                let bsdf = s.bsdf(hit).expect("non-specular");
                let Some(bs) = bsdf.sample(weyl(i, 1), Vec2::new(weyl(i, 2), weyl(i, 3)), Mode::Importance) else { continue };
                let flux = Vec3A::new(0.8, 0.7, 0.5) * (1.0 + 3.0 * weyl(i, 4));
                out.push([n3(flux).as_slice(), n3(bs.weight).as_slice()].concat());
            }
            // 20 inputs: each is drawn 20 000 times, and the test of the false-rejection rate
            // grades them under 400 seeds.
            out.truncate(20);
            out
        },
        // The grader compares means (inputs without u: flux, weight; outputs: the survival rate and
        // the mean flux carried on), so these mistakes are recognised within the noise of the
        // means.
        mistakes: &[
            Mistake { hint: "the flux not divided by the survival probability q (biased: the photons lose energy)", test: |x, g, e| near(g[0], e[0], 0.03) && (1..4).all(|c| near(g[c], e[c] * survival(x), 0.05 * e[c].abs().max(1e-9))) },
            Mistake { hint: "survival by the average channel instead of the largest (the flux then grows in its largest channel)", test: |x, g, _| near(g[0], ((x[3] + x[4] + x[5]) / 3.0).min(1.0), 0.03) },
            Mistake { hint: "the survival probability turned round: survive with probability q, not 1 − q", test: |x, g, _| near(g[0], 1.0 - survival(x), 0.03) },
        ],
    },
    // ----------------------------------------------------------------------------- chapter 5
    Exercise {
        id: "ch05-left-subtree",
        chapter: 5,
        title: "the median's place in a left-balanced kd-tree",
        file: "exercises/ch05_left_subtree.rs",
        uses: "",
        doc: "The number of nodes in the left subtree of a left-balanced binary tree of `n` nodes: every\nlevel full except the last, which is filled from the left. The kd-tree build puts the median\nphoton at this position of the photons it splits, so that the tree can be stored as a heap\n(node i's children at 2i and 2i + 1) without pointers.",
        signature: "pub fn left_subtree_size(n: usize) -> usize",
        formula: "with h = ⌊log₂ n⌋ levels below the root and L = n − (2^h − 1) nodes on the last: left = (2^(h−1) − 1) + min(L, 2^(h−1)) (Jensen 2001, §6.3)",
        hints: &[
            "n = 0 or 1: no left subtree.",
            "The left subtree holds a full tree of h − 1 levels, plus its share of the last level: at most half of a full last level.",
            "`usize::BITS - 1 - n.leading_zeros()` is ⌊log₂ n⌋.",
        ],
        algo: "pm",
        inputs: "tree sizes 0 to 3000 and around the powers of two up to 2²⁰",
        input_names: &["n"],
        output_names: &["left subtree size"],
        check: Check::Cases { relative: 0.0, absolute: 0.0 },
        partner: None,
        student: |x| vec![ex::ch05_left_subtree::left_subtree_size(x[0] as usize) as f64],
        reference: |x| vec![chapters::kdtree::left_subtree_size(x[0] as usize) as f64],
        generate: || {
            let mut n: Vec<usize> = (0..=3000).collect();
            for p in 12..=20 {
                n.extend([(1usize << p) - 1, 1 << p, (1 << p) + 1, (1 << p) + (1 << (p - 1)), (1 << p) + (1 << (p - 1)) + 1]);
            }
            n.into_iter().map(|v| vec![v as f64]).collect()
        },
        mistakes: &[
            Mistake { hint: "n / 2: the median of the photons, but not where a left-balanced tree puts its root (its last level fills from the left)", test: |x, g, _| g[0] == (x[0] / 2.0).floor() || g[0] == ((x[0] - 1.0) / 2.0).floor().max(0.0) },
            Mistake { hint: "off by one on a full tree: n = 2^(h+1) − 1 nodes have 2^h − 1 on each side", test: |_, g, e| (g[0] - e[0]).abs() == 1.0 },
        ],
    },
    Exercise {
        id: "ch05-heap-push",
        chapter: 5,
        title: "the k nearest: a bounded max-heap",
        file: "exercises/ch05_heap_push.rs",
        uses: "",
        doc: "Insert (`d2`, `item`) into the bounded max-heap `heap` of at most `k` candidates, the farthest\n(largest d²) at `heap[0]`, each parent at least as far as its children (children of i at\n2i + 1 and 2i + 2). While it holds fewer than k, add the candidate and sift it up; once it is\nfull (the caller pushes only candidates nearer than `heap[0]`), put the new one at the top in\nplace of the farthest and sift it down. The search then shrinks its radius to `heap[0]`.",
        signature: "#[allow(clippy::ptr_arg)] // it grows\npub fn heap_push<T: Copy>(heap: &mut Vec<(f32, T)>, k: usize, d2: f32, item: T)",
        formula: "a binary max-heap on d² of size ≤ k (Jensen 2001, §6.3.2, `locate_photons`)",
        hints: &[
            "Sift up: while the new entry is farther than its parent (i − 1) / 2, swap them.",
            "Sift down from the top: swap with the farther child while that child is farther.",
            "Once full, the farthest goes out and the new, nearer candidate takes its place at index 0.",
        ],
        algo: "pm",
        inputs: "the squared distances from points on the floor of cornell-box.toml to its photons, for k = 1, 5, 20 and 50, pushed as the k-nearest search pushes them",
        input_names: &["k", "max r²", "d² …"],
        output_names: &["the k kept, nearest first …", "final search radius²"],
        check: Check::Cases { relative: 0.0, absolute: 0.0 },
        partner: None,
        student: |x| knn_run(x, ex::ch05_heap_push::heap_push),
        reference: |x| knn_run(x, chapters::kdtree::heap_push),
        generate: || {
            let s = cornell();
            let ps = crate::chapters::photons::PhotonSettings { global: 400, caustic: 0, max_length: 9, seed: 5, iteration: 0 };
            let map = crate::chapters::photons::trace_map(&s, &ps, crate::chapters::photons::MapKind::Global, 400);
            let mut out = Vec::new();
            for (i, hit) in first_hits(&s, 4).iter().enumerate() {
                let k = [1.0, 5.0, 20.0, 50.0][i % 4];
                let d2: Vec<f64> = map.photons.iter().take(300).map(|p| f64::from((p.position() - hit.p).length_squared())).collect();
                out.push([&[k, f64::from(0.25 * s.bound_radius * s.bound_radius)][..], &d2].concat());
            }
            out
        },
        mistakes: &[
            Mistake { hint: "the search radius shrank below the k-th nearest distance: the top must be the farthest of the k kept (a max-heap, not a min-heap)", test: |_, g, e| g.len() == e.len() && g.last() < e.last() },
            Mistake { hint: "farther candidates kept than the k nearest: once full, the new candidate must replace the farthest (the top of a max-heap, index 0) and sift down", test: |_, g, e| g.len() == e.len() && g.last() > e.last() },
            Mistake { hint: "the heap must never hold more than k candidates", test: |_, g, e| g.len() > e.len() },
            Mistake { hint: "the k kept are not the k nearest: keep a max-heap (the farthest of the k at the top, index 0), and once full replace the top with the nearer candidate and sift it down", test: |_, g, e| g.len() == e.len() && g != e },
        ],
    },
    // ----------------------------------------------------------------------------- chapter 6
    Exercise {
        id: "ch06-radiance-estimate",
        chapter: 6,
        title: "the radiance estimate",
        file: "exercises/ch06_radiance_estimate.rs",
        uses: "use crate::chapters::photons::Photon;\nuse glam::Vec3A;",
        doc: "The photon map's radiance estimate at a surface point: `found` holds the photons found\n(squared distance, photon), `n` is the surface normal on the side the estimate is for,\n`r2` = r² the squared radius of the disc they were found in, `scale` the factor every photon's\nstored flux is multiplied by (1 / photons emitted). Sum, over the photons, `f(ω_p)` (the BSDF\nfor the photon's incoming direction `photon.from_direction()`) times its flux `photon.flux()`,\nand divide by the disc's area. Leave out photons that arrived from behind the surface and\nthose whose path is longer than `max_segments` (`photon.segments`). With fewer than\n`min_photons` found, or no disc, give no estimate (zero). With `cone` = Some(k_f), weigh each\nphoton by `crate::chapters::estimate::cone_filter(d, r, k_f).0` and multiply the area by its\n`.1` (exercise ch06-cone-filter).",
        signature: "#[allow(clippy::too_many_arguments)]\npub fn estimate_from_photons(found: &[(f32, &Photon)], n: Vec3A, r2: f32, min_photons: usize, max_segments: u32, scale: f32, cone: Option<f32>, f: &dyn Fn(Vec3A) -> Vec3A) -> Vec3A",
        formula: "L_r(x, ω) ≈ Σ_p f_r(x, ω_p, ω) ΔΦ_p / (π r²) (Jensen 1996, eq. 7); no estimate for k < 5 (lecture)",
        hints: &[
            "The disc's area is π r², and `r2` is already r².",
            "A photon from behind has `photon.from_direction().dot(n) <= 0`: it lit the other side.",
            "Check the number found first: fewer than `min_photons` gives zero.",
        ],
        algo: "pm-direct",
        inputs: "the photons found around points of cornell-box.toml's floor and walls (k = 3, 20 and 50), with a diffuse BSDF",
        input_names: &["n.x", "n.y", "n.z", "r2", "min_photons", "max_segments", "scale", "f.r", "f.g", "f.b", "cone k_f (0: none)", "photons: d², from.xyz, flux.rgb, segments …"],
        output_names: &["r", "g", "b"],
        check: Check::Cases { relative: 1e-4, absolute: 1e-12 },
        partner: None,
        student: |x| estimate_run(x, |fd, n, r2, min, max, scale, cone, fr| ex::ch06_radiance_estimate::estimate_from_photons(fd, n, r2, min, max, scale, cone, fr)),
        reference: |x| estimate_run(x, |fd, n, r2, min, max, scale, cone, fr| chapters::estimate::estimate_from_photons(fd, n, r2, min, max, scale, cone, fr)),
        generate: || {
            let s = cornell();
            let ps = crate::chapters::photons::PhotonSettings { global: 20_000, caustic: 0, max_length: 9, seed: 3, iteration: 0 };
            let map = crate::chapters::photons::trace_map(&s, &ps, crate::chapters::photons::MapKind::Global, 20_000);
            let tree = crate::chapters::kdtree::KdTree::build(map.photons);
            let mut out = Vec::new();
            let mut found = Vec::new();
            for (i, hit) in first_hits(&s, 5).iter().enumerate() {
                let k = [3, 20, 50][i % 3];
                let r2 = tree.nearest(hit.p, k, 0.04 * s.bound_radius * s.bound_radius, &mut found);
                let n = if i % 4 == 3 { -hit.facing_normal() } else { hit.facing_normal() };
                let mut x = vec![f64::from(n.x), f64::from(n.y), f64::from(n.z), f64::from(r2), 5.0, [9.0, 2.0][i % 2], f64::from(map.scale), 0.25, 0.2, 0.15, [0.0, 0.0, 1.1][i % 3]];
                for (d2, p) in &found {
                    x.extend([f64::from(*d2)]);
                    x.extend(n3(p.from_direction()));
                    x.extend(n3(p.flux()));
                    x.push(f64::from(p.segments));
                }
                out.push(x);
            }
            out
        },
        mistakes: &[
            Mistake { hint: INVERSE_PI, test: |_, g, e| scaled(g, e, PI) || scaled(g, e, 1.0 / PI) },
            Mistake { hint: "r instead of r²: the disc's area is π r², and `r2` is already squared", test: |x, g, e| scaled(g, e, x[3].sqrt()) || scaled(g, e, 1.0 / x[3].sqrt()) || scaled(g, e, x[3]) },
            Mistake { hint: "photons from behind the surface counted: skip those with from · n ≤ 0", test: |_, g, e| g.iter().zip(e).all(|(a, b)| *a >= *b) && g.iter().zip(e).any(|(a, b)| *a > *b * (1.0 + 1e-3)) },
            Mistake { hint: "the k < 5 rule: with fewer than `min_photons` photons found there is no estimate (zero)", test: |x, g, e| (((x.len() - 11) / 8) as f64) < x[4] && e.iter().all(|v| *v == 0.0) && g.iter().any(|v| *v != 0.0) },
        ],
    },
    Exercise {
        id: "ch06-cone-filter",
        chapter: 6,
        title: "the cone filter",
        file: "exercises/ch06_cone_filter.rs",
        uses: "",
        doc: "Jensen's cone filter: a photon `d` from the query point, found in a disc of radius `r`, weighs\nw_p = 1 − d / (k_f r) with the filter constant `kf` ≥ 1; the estimate is then divided by the\nfiltered disc's area, π r² times the normalisation 1 − 2 / (3 k_f). Return (w_p, normalisation).",
        signature: "pub fn cone_filter(d: f32, r: f32, kf: f32) -> (f32, f32)",
        formula: "w_pc = 1 − d_p / (k r); L ≈ Σ f_r ΔΦ_p w_pc / ((1 − 2/(3k)) π r²) (Jensen 2001, eqs. 7.6–7.7)",
        hints: &["The weight falls linearly from 1 at the query point to 1 − 1/k_f at the disc's edge.", "The normalisation makes the filter's weights integrate to the disc's area."],
        algo: "pm-direct --cone 1.1",
        inputs: "photon distances in discs of the radii the radiance estimate finds in cornell-box.toml, k_f from 1 to 3",
        input_names: &["d", "r", "kf"],
        output_names: &["weight", "normalisation"],
        check: Check::Cases { relative: 1e-5, absolute: 1e-7 },
        partner: None,
        student: |x| {
            let (w, n) = ex::ch06_cone_filter::cone_filter(f(x[0]), f(x[1]), f(x[2]));
            vec![f64::from(w), f64::from(n)]
        },
        reference: |x| {
            let (w, n) = chapters::estimate::cone_filter(f(x[0]), f(x[1]), f(x[2]));
            vec![f64::from(w), f64::from(n)]
        },
        generate: || (0..120).map(|i| { let r = 0.01 + 0.2 * f64::from(weyl(i, 1)); vec![r * f64::from(weyl(i, 2)), r, 1.0 + 2.0 * f64::from(weyl(i, 3))] }).collect(),
        mistakes: &[
            Mistake { hint: "the normalisation left out (it must be 1 − 2/(3 k_f), not 1)", test: |_, g, e| g.len() == 2 && (g[1] - 1.0).abs() < 1e-6 && (e[1] - 1.0).abs() > 1e-6 },
            Mistake { hint: "k_f left out of the weight: w = 1 − d / (k_f r)", test: |x, g, _| (g[0] - (1.0 - x[0] / x[1])).abs() < 1e-5 },
        ],
    },
    // ----------------------------------------------------------------------------- chapter 7
    Exercise {
        id: "ch07-final-gather",
        chapter: 7,
        title: "final gathering's estimate",
        file: "exercises/ch07_final_gather.rs",
        uses: "use glam::Vec3A;",
        doc: "Final gathering's Monte Carlo estimate of the indirect light at a camera vertex: `sum` is the\nsum over the gather rays of each ray's BSDF weight f_r |cos θ| / p times the radiance it\nbrought back (the global map's estimate where it landed); `rays` is the number of gather rays\ncast, including those whose BSDF sample failed (they brought nothing).",
        signature: "pub fn final_gather(sum: Vec3A, rays: u32) -> Vec3A",
        formula: "L_i ≈ (1/N) Σ_j f_r(ω_j) |cos θ_j| L(ω_j) / p(ω_j) (Jensen 1996; the lecture's final gathering)",
        hints: &["A Monte Carlo estimate is the mean of the samples: divide by every sample drawn."],
        algo: "pm",
        inputs: "sums of gather rays as final gathering in cornell-box.toml forms them, 8 to 512 rays",
        input_names: &["sum.r", "sum.g", "sum.b", "rays"],
        output_names: &["r", "g", "b"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| three(ex::ch07_final_gather::final_gather(v3(&x[0..3]), x[3] as u32)),
        reference: |x| three(chapters::pm::final_gather(v3(&x[0..3]), x[3] as u32)),
        generate: || (0..60).map(|i| { let n = [8.0, 16.0, 64.0, 500.0, 512.0][i % 5]; vec![n * 0.3 * f64::from(weyl(i, 1)), n * 0.2 * f64::from(weyl(i, 2)), n * 0.1 * f64::from(weyl(i, 3)), n] }).collect(),
        mistakes: &[
            Mistake { hint: "the sum not divided by the number of gather rays (a mean of N samples divides by N)", test: |x, g, e| scaled(g, e, x[3]) },
            Mistake { hint: "divided by N twice, or by N²", test: |x, g, e| scaled(g, e, 1.0 / x[3]) },
        ],
    },
    Exercise {
        id: "ch07-precomputed",
        chapter: 7,
        title: "precomputed radiance at a photon",
        file: "exercises/ch07_precomputed.rs",
        uses: "use glam::Vec3A;",
        doc: "Christensen's precomputed radiance: the radiance a Lambertian surface of reflectance `albedo`\nsends out when it receives the irradiance `irradiance` (estimated from the photons around it).\nFinal gathering then reads it instead of a full radiance estimate.",
        signature: "pub fn precomputed_radiance(albedo: Vec3A, irradiance: Vec3A) -> Vec3A",
        formula: "L = (ρ / π) · E, the Lambertian BRDF f_r = ρ / π (Christensen 1999)",
        hints: &["A Lambertian surface's BRDF is ρ / π, the same for all directions.", "L_r = ∫ f_r L_i cos θ dω = f_r · E for a constant f_r."],
        algo: "pm --precompute",
        inputs: "the reflectances of cornell-box.toml's materials with irradiances from its photon map",
        input_names: &["albedo.r", "albedo.g", "albedo.b", "E.r", "E.g", "E.b"],
        output_names: &["r", "g", "b"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| three(ex::ch07_precomputed::precomputed_radiance(v3(&x[0..3]), v3(&x[3..6]))),
        reference: |x| three(chapters::pm::precomputed_radiance(v3(&x[0..3]), v3(&x[3..6]))),
        generate: || {
            let albedos = [[0.63, 0.065, 0.05], [0.14, 0.45, 0.091], [0.725, 0.71, 0.68], [0.5, 0.5, 0.5]];
            (0..40).map(|i| { let a = albedos[i % 4]; [&a[..], &[3.0 * f64::from(weyl(i, 1)), 2.0 * f64::from(weyl(i, 2)), f64::from(weyl(i, 3))]].concat() }).collect()
        },
        mistakes: &[Mistake { hint: INVERSE_PI, test: |_, g, e| scaled(g, e, PI) || scaled(g, e, 1.0 / PI) }],
    },
    // ----------------------------------------------------------------------------- chapter 8
    Exercise {
        id: "ch08-ppm-update",
        chapter: 8,
        title: "the progressive photon mapping update",
        file: "exercises/ch08_ppm_update.rs",
        uses: "use glam::Vec3A;",
        doc: "One photon pass's update of a measurement point: it has collected `n` photons so far in\na disc of squared radius `r2`, with unnormalised reflected flux `tau`; this pass it found `m`\nphotons with reflected flux `phi_m`. It keeps the fraction `alpha` of the new photons and\nshrinks its disc so that the photon density stays. Return the new (N, R², τ). With no photon\nfound nothing changes.",
        signature: "pub fn ppm_update(n: f32, r2: f32, tau: Vec3A, m: f32, phi_m: Vec3A, alpha: f32) -> (f32, f32, Vec3A)",
        formula: "N' = N + αM, R'² = R² (N + αM)/(N + M), τ' = (τ + Φ_M)(N + αM)/(N + M) (Hachisuka, Ogaki & Jensen 2008, eqs. 7–11)",
        hints: &["α applies to the new photons M, not to N.", "The ratio (N + αM)/(N + M) shrinks R², not R.", "τ is scaled by the same ratio as the area, after adding Φ_M."],
        algo: "ppm",
        inputs: "measurement points of cornell-box.toml after a few passes, with photon counts and fluxes of a pass",
        input_names: &["N", "R²", "τ.r", "τ.g", "τ.b", "M", "Φ.r", "Φ.g", "Φ.b", "α"],
        output_names: &["N'", "R'²", "τ'.r", "τ'.g", "τ'.b"],
        check: Check::Cases { relative: 1e-5, absolute: 1e-12 },
        partner: None,
        student: |x| {
            let (n, r2, t) = ex::ch08_ppm_update::ppm_update(f(x[0]), f(x[1]), v3(&x[2..5]), f(x[5]), v3(&x[6..9]), f(x[9]));
            [&[f64::from(n), f64::from(r2)][..], &n3(t)].concat()
        },
        reference: |x| {
            let (n, r2, t) = chapters::ppm::ppm_update(f(x[0]), f(x[1]), v3(&x[2..5]), f(x[5]), v3(&x[6..9]), f(x[9]));
            [&[f64::from(n), f64::from(r2)][..], &n3(t)].concat()
        },
        generate: || {
            let s = cornell();
            let r = 0.1 * f64::from(s.bound_radius);
            (0..80)
                .map(|i| {
                    let n = [0.0, 2.0, 13.3, 120.7][i % 4];
                    let m = [0.0, 1.0, 4.0, 27.0, 3.0][i % 5];
                    let r2 = r * r * (0.2 + f64::from(weyl(i, 1)));
                    let tau = [n * 0.01 * f64::from(weyl(i, 2)), n * 0.008 * f64::from(weyl(i, 3)), n * 0.006];
                    let phi = [m * 0.01, m * 0.009 * f64::from(weyl(i, 4)), m * 0.005];
                    [&[n, r2][..], &tau, &[m], &phi, &[[2.0 / 3.0, 0.7][i % 2]]].concat()
                })
                .collect()
        },
        mistakes: &[
            Mistake { hint: "α applied to N instead of M: N' = N + αM", test: |x, g, _| x[5] > 0.0 && (g[0] - (x[9] * x[0] + x[5])).abs() < 1e-3 },
            Mistake { hint: "the radius shrunk by the ratio instead of its square: the ratio (N + αM)/(N + M) is (R'/R)²", test: |x, g, e| x[5] > 0.0 && (g[1] - x[1] * ((e[1] / x[1]).sqrt())).abs() < 1e-4 * x[1] },
            Mistake { hint: "τ not scaled by the shrink: τ' = (τ + Φ_M) (N + αM)/(N + M)", test: |x, g, _| x[5] > 0.0 && (2..5).all(|c| (g[c] - (x[c] + x[c + 4])).abs() < 1e-5 * (x[c] + x[c + 4]).abs() + 1e-9) },
        ],
    },
    Exercise {
        id: "ch08-radius-schedule",
        chapter: 8,
        title: "the radius schedule of Knaus and Zwicker",
        file: "exercises/ch08_radius_schedule.rs",
        uses: "",
        doc: "The squared radius r_i² of iteration `i` (1-based) of probabilistic progressive photon mapping,\nfrom the first one `r1_2` = r_1²: each iteration shrinks it by (i + α)/(i + 1), so that the\nvariance and the bias both vanish. (Compute the product in f64.)",
        signature: "pub fn radius2_schedule(r1_2: f32, i: u32, alpha: f32) -> f32",
        formula: "r_{i+1}² = r_i² (i + α)/(i + 1), so r_i² = r_1² Π_{k=1}^{i−1} (k + α)/(k + 1) (Knaus & Zwicker 2011, eq. 15)",
        hints: &["Iteration 1 has r_1² itself: the product over k = 1 … i − 1 is empty.", "The factor is (k + α)/(k + 1), on the squared radius."],
        algo: "bpm",
        inputs: "the first radii of the shipped scenes (0.1 and 0.003 of their radii), iterations 1 to 1000, α = 2/3 and 0.7",
        input_names: &["r1²", "i", "α"],
        output_names: &["r_i²"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| one(ex::ch08_radius_schedule::radius2_schedule(f(x[0]), x[1] as u32, f(x[2]))),
        reference: |x| one(chapters::ppm::radius2_schedule(f(x[0]), x[1] as u32, f(x[2]))),
        generate: || {
            let mut out = Vec::new();
            for name in ["cornell-box.toml", "pool-caustic.toml"] {
                let r = f64::from(scene(name, 16).bound_radius);
                for frac in [0.1, 0.003] {
                    for i in [1.0, 2.0, 3.0, 7.0, 64.0, 1000.0] {
                        for a in [2.0 / 3.0, 0.7] {
                            out.push(vec![(frac * r) * (frac * r), i, a]);
                        }
                    }
                }
            }
            out
        },
        mistakes: &[
            Mistake { hint: "the factor applied to r instead of r² (or squared twice)", test: |x, g, e| x[1] > 1.0 && ((g[0] - x[0] * (e[0] / x[0]).sqrt()).abs() < 1e-4 * g[0] || (g[0] - x[0] * (e[0] / x[0]).powi(2)).abs() < 1e-4 * g[0]) },
            Mistake { hint: "one factor too many: iteration 1 uses r_1² itself (the product runs to i − 1)", test: |x, g, e| x[1] >= 1.0 && (g[0] - e[0] * (x[1] + x[2]) / (x[1] + 1.0)).abs() < 1e-4 * e[0] },
        ],
    },
    // ----------------------------------------------------------------------------- chapter 9
    Exercise {
        id: "ch09-merge-weight",
        chapter: 9,
        title: "the MIS weight of a merge",
        file: "exercises/ch09_merge_weight.rs",
        uses: "use crate::sampling::Heuristic;",
        doc: "The MIS weight of merging camera vertex z_j with light vertex y_i: the merge's density against\nevery other technique of the same path, through the recursive sums both subpaths carry\n(`light_d_vcm`, `light_d_vm` of y_i; `camera_d_vcm`, `camera_d_vm` of z_j). `pdf_w` is the camera\nvertex's BSDF density toward y_{i−1} (with roulette), `pdf_rev_w` the reverse one (toward\nz_{j−1}), `vc_weight` = Mis(1/η_VCM) (0 without connections). Mis(x) = `heuristic.mis(x)`.",
        signature: "#[allow(clippy::too_many_arguments)]\npub fn merge_weight(heuristic: Heuristic, light_d_vcm: f32, light_d_vm: f32, camera_d_vcm: f32, camera_d_vm: f32, pdf_w: f32, pdf_rev_w: f32, vc_weight: f32) -> f32",
        formula: "w = 1 / (w_light + 1 + w_camera), w_light = d_vcm^y vc_weight + d_vm^y Mis(p_ω), w_camera = d_vcm^z vc_weight + d_vm^z Mis(p_ω,rev) (Georgiev 2012, tech. rep. (37)–(39))",
        hints: &["The merge itself counts 1 in the denominator.", "The light side uses the density of the camera vertex's BSDF toward the light subpath's previous vertex; the camera side the reverse one."],
        algo: "bpm",
        inputs: "the MIS sums of subpaths through three Cornell boxes with BPM's and VCM's constants",
        input_names: &["heuristic", "light d_vcm", "light d_vm", "camera d_vcm", "camera d_vm", "pdf_w", "pdf_rev_w", "vc_weight"],
        output_names: &["weight"],
        check: Check::Cases { relative: 1e-4, absolute: 1e-9 },
        partner: None,
        student: |x| one(ex::ch09_merge_weight::merge_weight(heuristic(x[0]), f(x[1]), f(x[2]), f(x[3]), f(x[4]), f(x[5]), f(x[6]), f(x[7]))),
        reference: |x| one(chapters::bpm::merge_weight(heuristic(x[0]), f(x[1]), f(x[2]), f(x[3]), f(x[4]), f(x[5]), f(x[6]), f(x[7]))),
        generate: || {
            let st = subpath_states();
            let mut out = Vec::new();
            for i in 0..st.len().saturating_sub(1) {
                let (h, l, p, r, _, d, _, vc) = st[i];
                let c = st[(i * 5 + 2) % st.len()].1;
                if d {
                    continue;
                }
                out.push(vec![f64::from(u8::from(h == Heuristic::Power)), f64::from(l.d_vcm), f64::from(l.d_vm), f64::from(c.d_vcm), f64::from(c.d_vm), f64::from(p), f64::from(r), f64::from(vc)]);
            }
            out
        },
        mistakes: &[
            Mistake {
                hint: "the merge's own 1 missing from the denominator",
                test: |x, g, _| {
                    let m = |v: f64| if x[0] > 0.5 { v * v } else { v };
                    let s = x[1] * x[7] + x[2] * m(x[5]) + x[3] * x[7] + x[4] * m(x[6]);
                    s > 0.0 && (g[0] - 1.0 / s).abs() < 1e-3 / s
                },
            },
            Mistake {
                hint: "the heuristic's power left out of the densities (`heuristic.mis`)",
                test: |x, g, _| {
                    let s = x[1] * x[7] + x[2] * x[5] + x[3] * x[7] + x[4] * x[6];
                    x[0] > 0.5 && (g[0] - 1.0 / (1.0 + s)).abs() < 1e-4
                },
            },
            Mistake {
                hint: "the densities of the two sides swapped: the light side takes the density toward the light subpath",
                test: |x, g, _| {
                    let m = |v: f64| if x[0] > 0.5 { v * v } else { v };
                    let s = x[1] * x[7] + x[2] * m(x[6]) + x[3] * x[7] + x[4] * m(x[5]);
                    (g[0] - 1.0 / (1.0 + s)).abs() < 1e-4
                },
            },
        ],
    },
    Exercise {
        id: "ch09-merge-contribution",
        chapter: 9,
        title: "what a merge adds",
        file: "exercises/ch09_merge_contribution.rs",
        uses: "use glam::Vec3A;",
        doc: "What one merge of a camera vertex with a light vertex adds (before the camera subpath's\nthroughput): the light vertex's throughput `light_beta` (its flux), the camera vertex's BSDF\ntoward it — `f_cos` is f_r times |cos θ| at the camera vertex, and the photon's flux already\nholds that cosine — the merge's MIS weight, all over the area of the merging disc (`r2` = r²)\nand the number of light paths `light_paths`.",
        signature: "pub fn merge_contribution(light_beta: Vec3A, f_cos: Vec3A, cos: f32, weight: f32, r2: f32, light_paths: f32) -> Vec3A",
        formula: "ΔL = w · f_r · β_y / (π r² N_light), f_r = f_cos / |cos θ| (Georgiev et al. 2012, eq. 10; chapter 6's estimate)",
        hints: &["This is the radiance estimate of chapter 6 for one photon: the disc's area is π r².", "Divide f_cos by the cosine: the photon's flux already accounts for it.", "Each of the N light paths is a photon: divide by N."],
        algo: "bpm",
        inputs: "light-vertex throughputs and BSDF values at the first hits of cornell-box.toml, with BPM's radii",
        input_names: &["beta.r", "beta.g", "beta.b", "f_cos.r", "f_cos.g", "f_cos.b", "cos", "weight", "r2", "light_paths"],
        output_names: &["r", "g", "b"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| three(ex::ch09_merge_contribution::merge_contribution(v3(&x[0..3]), v3(&x[3..6]), f(x[6]), f(x[7]), f(x[8]), f(x[9]))),
        reference: |x| three(chapters::bpm::merge_contribution(v3(&x[0..3]), v3(&x[3..6]), f(x[6]), f(x[7]), f(x[8]), f(x[9]))),
        generate: || {
            let s = cornell();
            let r = 0.003 * s.bound_radius;
            let mut out = Vec::new();
            for (i, hit) in first_hits(&s, 10).iter().enumerate() {
                let bsdf = s.bsdf(hit).expect("non-specular");
                let wi = unit(hit.facing_normal() + Vec3A::new(weyl(i, 1) - 0.5, weyl(i, 2) - 0.5, weyl(i, 3) - 0.5));
                let e = bsdf.eval(wi, Mode::Radiance);
                let cos = wi.dot(bsdf.shading_normal()).abs();
                if !(cos > 0.0) || e.f_cos.max_element() <= 0.0 {
                    continue;
                }
                let beta = Vec3A::new(20.0 * weyl(i, 4), 15.0 * weyl(i, 5), 10.0);
                let r2 = crate::chapters::ppm::radius2_schedule(r * r, 1 + (i as u32 % 9), 2.0 / 3.0);
                out.push([n3(beta).as_slice(), n3(e.f_cos).as_slice(), &[f64::from(cos), f64::from(0.1 + 0.9 * weyl(i, 6)), f64::from(r2), 262_144.0]].concat());
            }
            out
        },
        mistakes: &[
            Mistake { hint: INVERSE_PI, test: |_, g, e| scaled(g, e, PI) || scaled(g, e, 1.0 / PI) },
            Mistake { hint: "r instead of r²: the disc's area is π r², and `r2` is already squared", test: |x, g, e| scaled(g, e, x[8].sqrt()) || scaled(g, e, x[8]) },
            Mistake { hint: "f_cos not divided by the cosine: the photon's flux already holds cos θ (a missing 1/cos)", test: |x, g, e| scaled(g, e, x[6]) },
            Mistake { hint: "a missing 1 / N_light: every light path is a photon", test: |x, g, e| scaled(g, e, x[9]) },
        ],
    },
    // ----------------------------------------------------------------------------- chapter 10
    Exercise {
        id: "ch10-mis-constants",
        chapter: 10,
        title: "η_VCM and the constants of the MIS",
        file: "exercises/ch10_mis_constants.rs",
        uses: "use crate::sampling::Heuristic;",
        doc: "VCM's constants for an iteration of merging radius r (`r2` = r²) and `light_paths` light\nsubpaths: η_VCM compares a merge's density with a connection's. Return\n(vm_weight, vc_weight): Mis(η_VCM) if merging is on (else 0), and Mis(1/η_VCM) if merging and\nconnections are both on (else 0), Mis(x) = `heuristic.mis(x)`.",
        signature: "pub fn mis_constants(heuristic: Heuristic, r2: f32, light_paths: f32, merging: bool, connections: bool) -> (f32, f32)",
        formula: "η_VCM = π r² N_light (Georgiev 2012, tech. rep. (20)); vm_weight = Mis(η_VCM), vc_weight = Mis(1/η_VCM)",
        hints: &["A merge's density is that of the light vertex times the disc's area π r², and there are N_light light paths to merge with.", "Without merging nothing is merged, so no weight counts the merges: both constants are 0."],
        algo: "vcm",
        inputs: "the merging radii of the shipped scenes over 1000 iterations, 512 × 512 light paths, all four switch settings",
        input_names: &["heuristic", "r2", "light_paths", "merging", "connections"],
        output_names: &["vm_weight", "vc_weight"],
        check: Check::Cases { relative: 1e-5, absolute: 0.0 },
        partner: None,
        student: |x| {
            let (a, b) = ex::ch10_mis_constants::mis_constants(heuristic(x[0]), f(x[1]), f(x[2]), x[3] > 0.5, x[4] > 0.5);
            vec![f64::from(a), f64::from(b)]
        },
        reference: |x| {
            let (a, b) = chapters::vcm::mis_constants(heuristic(x[0]), f(x[1]), f(x[2]), x[3] > 0.5, x[4] > 0.5);
            vec![f64::from(a), f64::from(b)]
        },
        generate: || {
            let mut out = Vec::new();
            for name in ["cornell-box.toml", "cornell-large-glass-point.toml", "pool-caustic.toml"] {
                let r = 0.003 * scene(name, 16).bound_radius;
                for i in [1, 10, 1000] {
                    let r2 = crate::chapters::ppm::radius2_schedule(r * r, i, 2.0 / 3.0);
                    for (m, c) in [(1.0, 1.0), (1.0, 0.0), (0.0, 1.0), (0.0, 0.0)] {
                        for h in [0.0, 1.0] {
                            out.push(vec![h, f64::from(r2), 262_144.0, m, c]);
                        }
                    }
                }
            }
            out
        },
        mistakes: &[
            Mistake { hint: "η_VCM off by a factor π: η_VCM = π r² N_light", test: |x, g, e| x[3] > 0.5 && (scaled(&g[..1], &e[..1], if x[0] > 0.5 { PI * PI } else { PI }) || scaled(&g[..1], &e[..1], if x[0] > 0.5 { 1.0 / (PI * PI) } else { 1.0 / PI })) },
            Mistake { hint: "vc_weight = Mis(η_VCM) instead of Mis(1 / η_VCM)", test: |x, g, e| x[3] > 0.5 && x[4] > 0.5 && (g[1] - e[0]).abs() < 1e-4 * e[0] },
            Mistake { hint: "the heuristic's power left out: Mis(x) = x² for the power heuristic", test: |x, g, e| x[0] > 0.5 && x[3] > 0.5 && (g[0] - e[0].sqrt()).abs() < 1e-4 * e[0].sqrt() },
            Mistake { hint: "the switches: vm_weight is 0 without merging, vc_weight 0 unless both are on", test: |x, g, _| (x[3] < 0.5 && g[0] != 0.0) || ((x[3] < 0.5 || x[4] < 0.5) && g[1] != 0.0) },
        ],
    },
    Exercise {
        id: "ch10-connection-weight",
        chapter: 10,
        title: "a connection's MIS weight against merges",
        file: "exercises/ch10_connection_weight.rs",
        uses: "use crate::chapters::subpath::SubpathMis;\nuse crate::sampling::Heuristic;",
        doc: "The MIS weight of joining light vertex y (sums `light`) to camera vertex z (sums `cam`) by a\nshadow ray, against every other technique of the path, connections and merges: `cam_pdf_a` is\nz's BSDF density of y in area measure at y, `cam_rev_pdf_w` z's density back toward z's\nprevious vertex, `light_pdf_a` and `light_rev_pdf_w` the same from y. `vm_weight` = Mis(η_VCM)\ncounts the merges (0 in BDPT). Mis(x) = `heuristic.mis(x)`.",
        signature: "#[allow(clippy::too_many_arguments)]\npub fn connection_weight(heuristic: Heuristic, light: SubpathMis, cam: SubpathMis, cam_pdf_a: f32, cam_rev_pdf_w: f32, light_pdf_a: f32, light_rev_pdf_w: f32, vm_weight: f32) -> f32",
        formula: "w = 1/(w_light + 1 + w_camera), w_light = Mis(p_A,z→y) (vm_weight + d_vcm^y + d_vc^y Mis(p_rev,y)), w_camera = Mis(p_A,y→z) (vm_weight + d_vcm^z + d_vc^z Mis(p_rev,z)) (Georgiev 2012, tech. rep. (40), (41), (37))",
        hints: &["The light side's sums are multiplied by the camera vertex's density of y, and the other way round.", "In VCM a merge at y is one more technique on the light side: vm_weight joins d_vcm in both brackets."],
        algo: "vcm",
        inputs: "the MIS sums and densities of subpaths through three Cornell boxes, with BDPT's and VCM's constants",
        input_names: &["heuristic", "light d_vcm", "light d_vc", "light d_vm", "cam d_vcm", "cam d_vc", "cam d_vm", "cam_pdf_a", "cam_rev_pdf_w", "light_pdf_a", "light_rev_pdf_w", "vm_weight"],
        output_names: &["weight"],
        check: Check::Cases { relative: 1e-4, absolute: 1e-9 },
        partner: None,
        student: |x| one(ex::ch10_connection_weight::connection_weight(heuristic(x[0]), mis_of(&x[1..4]), mis_of(&x[4..7]), f(x[7]), f(x[8]), f(x[9]), f(x[10]), f(x[11]))),
        reference: |x| one(chapters::subpath::connection_weight(heuristic(x[0]), mis_of(&x[1..4]), mis_of(&x[4..7]), f(x[7]), f(x[8]), f(x[9]), f(x[10]), f(x[11]))),
        generate: || {
            let st = subpath_states();
            let mut out = Vec::new();
            for i in 0..st.len().saturating_sub(1) {
                let (h, l, p, r, c, d, vm, _) = st[i];
                let (_, cm, p2, r2, c2, d2, ..) = st[(i * 3 + 1) % st.len()];
                if d || d2 {
                    continue;
                }
                let g = 0.3 + weyl(i, 1);
                out.push([&[f64::from(u8::from(h == Heuristic::Power))][..], &mis_flat(l), &mis_flat(cm), &[f64::from(p * c2 * g), f64::from(r2), f64::from(p2 * c * g), f64::from(r), f64::from(vm)]].concat());
            }
            out
        },
        mistakes: &[
            Mistake {
                hint: "vm_weight left out: that is BDPT's weight, and VCM's merges must count in its denominator",
                test: |x, g, _| {
                    let m = |v: f64| if x[0] > 0.5 { v * v } else { v };
                    let wl = m(x[7]) * (x[1] + x[2] * m(x[10]));
                    let wc = m(x[9]) * (x[4] + x[5] * m(x[8]));
                    x[11] > 0.0 && (g[0] - 1.0 / (wl + 1.0 + wc)).abs() < 1e-4
                },
            },
            Mistake {
                hint: "the technique's own 1 missing from the denominator",
                test: |x, g, _| {
                    let m = |v: f64| if x[0] > 0.5 { v * v } else { v };
                    let wl = m(x[7]) * (x[11] + x[1] + x[2] * m(x[10]));
                    let wc = m(x[9]) * (x[11] + x[4] + x[5] * m(x[8]));
                    (g[0] - 1.0 / (wl + wc)).abs() < 1e-4 / (wl + wc)
                },
            },
            Mistake {
                hint: "the heuristic's power left out of the densities (`heuristic.mis`)",
                test: |x, g, _| {
                    let wl = x[7] * (x[11] + x[1] + x[2] * x[10]);
                    let wc = x[9] * (x[11] + x[4] + x[5] * x[8]);
                    x[0] > 0.5 && (g[0] - 1.0 / (wl + 1.0 + wc)).abs() < 1e-3
                },
            },
        ],
    },
];

/// Runs the k-nearest search's pushes: input [k, max r², d²…]; output the kept d² (ascending) and
/// the final search radius².
fn knn_run(x: &[f64], push: impl Fn(&mut Vec<(f32, u32)>, usize, f32, u32)) -> Vec<f64> {
    let k = x[0] as usize;
    let mut r2 = x[1] as f32;
    let mut heap: Vec<(f32, u32)> = Vec::with_capacity(k);
    for (i, &d2) in x[2..].iter().enumerate() {
        let d2 = d2 as f32;
        if d2 < r2 {
            push(&mut heap, k, d2, i as u32);
            if heap.len() > k {
                break;
            }
            if heap.len() == k {
                r2 = heap[0].0;
            }
        }
    }
    let mut kept: Vec<f64> = heap.iter().map(|(d, _)| f64::from(*d)).collect();
    kept.sort_by(f64::total_cmp);
    kept.push(f64::from(r2));
    kept
}

type EstimateFn = fn(&[(f32, &crate::chapters::photons::Photon)], Vec3A, f32, usize, u32, f32, Option<f32>, &dyn Fn(Vec3A) -> Vec3A) -> Vec3A;

/// Runs a radiance estimate on the photons of the input (see the exercise's input names).
fn estimate_run(x: &[f64], est: EstimateFn) -> Vec<f64> {
    use crate::chapters::photons::Photon;
    let n = v3(&x[0..3]);
    let fr = v3(&x[7..10]);
    let cone = (x[10] > 0.0).then_some(x[10] as f32);
    let photons: Vec<(f32, Photon)> = x[11..]
        .chunks(8)
        .filter(|c| c.len() == 8)
        .map(|c| (c[0] as f32, Photon::new(Vec3A::ZERO, v3(&c[1..4]), v3(&c[4..7]), c[7] as u32)))
        .collect();
    let found: Vec<(f32, &Photon)> = photons.iter().map(|(d, p)| (*d, p)).collect();
    three(est(&found, n, f(x[3]), x[4] as usize, x[5] as u32, f(x[6]), cone, &|_| fr))
}
