//! The stress suite for numerical stability (`cesta stress`, `tests/app_stress.rs`): scenes at scales
//! from 1e-4 to 1e4 and far from the origin, a white furnace, degenerate input, extreme indices of
//! refraction and Phong exponents, the poles of the sampling routines, and tiny and huge photon
//! radii. Every case renders with every algorithm it is given and checks the output invariants (no
//! NaN, no infinity, no negative value; rejected samples counted and bounded) besides its own
//! claim. Each case reports pass or fail with its numbers.
//!
//! The statistical checks compare block means (4 × 4 blocks of a 32 × 32 image) with a z-test:
//! z = mean difference / standard error of the difference over blocks; |z| < 4 passes (a false
//! alarm about once in 16 000 per comparison), and a check whose standard error exceeds 2 % fails
//! as inconclusive, so that noise cannot hide an error. A relative difference below 10⁻⁵ also
//! passes: that is single-precision rounding, which paired renders of the same paths can resolve
//! (see [`ROUNDING`]). The biased photon methods get an explicit bias allowance, stated in the case.

use crate::film::Image;
use crate::load::load_str;
use crate::math::unit;
use crate::options::Options;
use crate::render::{render_with_threads, AlgorithmEntry, Settings, Stop};
use crate::sampling::{sample_cos_hemisphere, sample_uniform_disk, sample_phong_lobe, sample_uniform_sphere, sample_uniform_triangle, cos_hemisphere_pdf, phong_lobe_pdf};
use crate::scene::Scene;
use glam::{Vec2, Vec3A};
use std::path::Path;

/// One case's verdict.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub case: String,
    pub algo: String,
    pub passed: bool,
    /// The numbers the verdict rests on.
    pub detail: String,
}

/// Resolution of the stress renders.
const RES: u32 = 32;
/// Largest fraction of rejected (non-finite or negative) samples tolerated.
const MAX_REJECTED: f64 = 1e-4;

/// A closed room of half-size `s` centred at `offset`, inward-facing diffuse walls, a ceiling light
/// of radiance 4 (an emissive quad facing down), a diffuse and a glass sphere, the camera inside.
/// Radiance is scale-free: the same image at every `s` and `offset`.
#[must_use]
pub fn room(s: f64, offset: [f64; 3], extra_materials: &str, extra_objects: &str) -> String {
    let p = |x: f64, y: f64, z: f64| format!("[{:e}, {:e}, {:e}]", offset[0] + s * x, offset[1] + s * y, offset[2] + s * z);
    let quad = |a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3], m: &str| {
        let emission = if m == "lamp" { "emission = [4, 4, 4]\n" } else { "" };
        format!(
            "[[objects]]\ntype = \"triangles\"\nmaterial = \"{m}\"\n{emission}positions = [{}, {}, {}, {}]\nindices = [[0, 1, 2], [0, 2, 3]]\n\n",
            p(a[0], a[1], a[2]),
            p(b[0], b[1], b[2]),
            p(c[0], c[1], c[2]),
            p(d[0], d[1], d[2])
        )
    };
    let mut t = format!(
        "[camera]\nposition = {}\nlook_at = {}\nup = [0, 0, 1]\nfov = 60\nresolution = [{RES}, {RES}]\n\n[render]\nmax_length = 8\n\n",
        p(0.0, -0.9, 0.0),
        p(0.0, 0.0, -0.2)
    );
    t += "[materials.wall]\ntype = \"diffuse\"\nalbedo = [0.7, 0.6, 0.5]\n\n[materials.ball]\ntype = \"diffuse\"\nalbedo = [0.3, 0.5, 0.7]\n\n";
    t += "[materials.glass]\ntype = \"dielectric\"\nior = 1.5\n\n[materials.lamp]\ntype = \"diffuse\"\nalbedo = [0, 0, 0]\n\n";
    t += extra_materials;
    // Walls, counter-clockwise seen from inside (their normals point in).
    t += &quad([-1., -1., -1.], [1., -1., -1.], [1., 1., -1.], [-1., 1., -1.], "wall"); // floor
    t += &quad([-1., -1., 1.], [-1., 1., 1.], [1., 1., 1.], [1., -1., 1.], "wall"); // ceiling
    t += &quad([-1., 1., -1.], [1., 1., -1.], [1., 1., 1.], [-1., 1., 1.], "wall"); // back
    t += &quad([-1., -1., -1.], [-1., -1., 1.], [1., -1., 1.], [1., -1., -1.], "wall"); // front
    t += &quad([-1., -1., -1.], [-1., 1., -1.], [-1., 1., 1.], [-1., -1., 1.], "wall"); // left
    t += &quad([1., -1., -1.], [1., -1., 1.], [1., 1., 1.], [1., 1., -1.], "wall"); // right
    t += &quad([-0.3, -0.3, 0.99], [-0.3, 0.3, 0.99], [0.3, 0.3, 0.99], [0.3, -0.3, 0.99], "lamp");
    t += &format!("[[objects]]\ntype = \"sphere\"\ncentre = {}\nradius = {:e}\nmaterial = \"ball\"\n\n", p(-0.4, 0.2, -0.65), 0.35 * s);
    t += &format!("[[objects]]\ntype = \"sphere\"\ncentre = {}\nradius = {:e}\nmaterial = \"glass\"\n\n", p(0.4, 0.1, -0.65), 0.35 * s);
    t += extra_objects;
    t
}

/// A white furnace: a uniform background of radiance 1 around a diffuse sphere of albedo 1, a
/// mirror of reflectance 1 and a glass sphere of index `ior` (lossless). Every pixel's exact value
/// is 1 (`[render] analytic`), up to the energy lost beyond `max_length` segments.
#[must_use]
pub fn furnace(ior: f32, extra_materials: &str, extra_objects: &str) -> String {
    let mut t = format!(
        "[camera]\nposition = [0, -4, 0]\nlook_at = [0, 0, 0]\nup = [0, 0, 1]\nfov = 50\nresolution = [{RES}, {RES}]\n\n[render]\nmax_length = 40\nanalytic = [1, 1, 1]\n\n"
    );
    t += "[materials.white]\ntype = \"diffuse\"\nalbedo = [1, 1, 1]\n\n[materials.mirror]\ntype = \"mirror\"\n\n";
    t += &format!("[materials.glass]\ntype = \"dielectric\"\nior = {ior}\n\n");
    t += extra_materials;
    t += "[[objects]]\ntype = \"sphere\"\ncentre = [-1.1, 0, 0]\nradius = 0.5\nmaterial = \"white\"\n\n";
    t += "[[objects]]\ntype = \"sphere\"\ncentre = [0, 0.5, 0]\nradius = 0.5\nmaterial = \"mirror\"\n\n";
    t += "[[objects]]\ntype = \"sphere\"\ncentre = [1.1, 0, 0]\nradius = 0.5\nmaterial = \"glass\"\n\n";
    t += extra_objects;
    t += "[[lights]]\ntype = \"background\"\nradiance = [1, 1, 1]\n";
    t
}

fn scene(text: &str, name: &str) -> Result<Scene, String> {
    load_str(text, Path::new(name)).map_err(|e| e.to_string())
}

/// Renders `spp` iterations; returns the image and the fraction of rejected samples.
/// `options` are handed to every algorithm, each taking those it has; one it refuses gives an
/// image of NaN, so that the case fails (with the refusal printed).
fn run(scene: &Scene, entry: &AlgorithmEntry, spp: u32, seed: u64, options: Options) -> (Image, f64) {
    let settings = Settings { max_length: scene.max_length.unwrap_or(10), seed, ..Settings::default() };
    let a = match entry.build(scene, &settings, &options.restricted(entry.options)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("stress: {}: {e}", entry.name);
            let (w, h) = (scene.camera.width, scene.camera.height);
            return (Image { width: w, height: h, pixels: vec![glam::Vec3A::NAN; (w * h) as usize] }, 1.0);
        }
    };
    let (film, stats) = render_with_threads(scene, a.as_ref(), &settings, Stop::Iterations(spp), 0, false, None);
    let samples = f64::from(scene.camera.width * scene.camera.height) * f64::from(spp.max(1));
    (film.image(), stats.rejected as f64 / samples)
}

/// Photon settings small enough for 32 × 32 stress renders.
fn small_photons() -> Options {
    Options::new().with("photons", 8_000).with("caustic-photons", 2_000).with("gather-rays", 4).with("merge-radius", 0.02)
}

/// The output invariants: every value finite and non-negative, rejected samples bounded.
fn invariants(img: &Image, rejected: f64) -> Result<(), String> {
    if let Some((i, p)) = img.pixels.iter().enumerate().find(|(_, p)| !p.is_finite() || p.min_element() < 0.0) {
        return Err(format!("pixel {i} is {p}"));
    }
    if rejected > MAX_REJECTED {
        return Err(format!("{:.2e} of the samples rejected (bound {MAX_REJECTED:e})", rejected));
    }
    Ok(())
}

/// Block means of the channel average, 4 × 4 blocks.
fn blocks(img: &Image) -> Vec<f64> {
    let bs = 4;
    let (bw, bh) = (img.width / bs, img.height / bs);
    let mut out = vec![0.0; (bw * bh) as usize];
    for y in 0..bh * bs {
        for x in 0..bw * bs {
            let p = img.pixels[(y * img.width + x) as usize];
            out[((y / bs) * bw + x / bs) as usize] += f64::from(p.x + p.y + p.z) / 3.0 / f64::from(bs * bs);
        }
    }
    out
}

/// Largest relative standard error a statistical check accepts: a noisier render could hide a
/// real error, so it fails as inconclusive instead of passing.
const MAX_SE: f64 = 0.02;

/// Fails a check whose relative standard error `se` is above [`MAX_SE`].
fn powerful(se: f64) -> Result<(), String> {
    if se > MAX_SE {
        Err(format!("too noisy to tell: standard error {:.1} % (at most {:.0} %); use more --spp", 100.0 * se, 100.0 * MAX_SE))
    } else {
        Ok(())
    }
}

/// z of the mean block difference a − b (paired blocks), and the mean relative difference; fails
/// if the comparison is too noisy ([`powerful`]).
fn paired_z(a: &Image, b: &Image) -> Result<(f64, f64), String> {
    let (ba, bb) = (blocks(a), blocks(b));
    let d: Vec<f64> = ba.iter().zip(&bb).map(|(x, y)| x - y).collect();
    let n = d.len() as f64;
    let m = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    let mb = bb.iter().sum::<f64>() / n;
    let z = if var > 0.0 { m / (var / n).sqrt() } else if m.abs() < 1e-12 { 0.0 } else { f64::INFINITY };
    powerful((var / n).sqrt() / mb.max(1e-12))?;
    Ok((z, m / mb.max(1e-12)))
}

/// z of the image mean against `value`, from the spread of its block means, and the relative bias;
/// fails if the comparison is too noisy ([`powerful`]).
fn z_against(img: &Image, value: f64) -> Result<(f64, f64), String> {
    let b = blocks(img);
    let n = b.len() as f64;
    let m = b.iter().sum::<f64>() / n;
    let var = b.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    let z = if var > 0.0 { (m - value) / (var / n).sqrt() } else if (m - value).abs() < 1e-6 { 0.0 } else { f64::INFINITY };
    powerful((var / n).sqrt() / value)?;
    Ok((z, (m - value) / value))
}

/// The mean of a passive scene in a furnace of radiance 1 cannot exceed 1 (3 % left for noise).
fn at_most_one(img: &Image, note: &str) -> Result<String, String> {
    let b = blocks(img);
    let m = b.iter().sum::<f64>() / b.len() as f64;
    let detail = format!("mean {m:.4}, at most 1.03 ({note})");
    if m <= 1.03 { Ok(detail) } else { Err(detail) }
}

/// Whether `entry` is one of the (consistent but biased) photon-density methods.
fn biased(entry: &AlgorithmEntry) -> bool {
    matches!(entry.name, "pm-direct" | "pm" | "ppm" | "bpm" | "vcm")
}

/// How many times the iterations an algorithm needs to reach the checks' precision (light tracing
/// spreads its paths over everything the light reaches, not just what the camera sees).
fn noisy(entry: &AlgorithmEntry) -> u32 {
    match entry.name {
        "lt" => 16,
        "bpm" => 8,
        _ => 1,
    }
}

/// The verdict of a two-sided check: |z| < 4, or a relative difference within [`ROUNDING`] (for a
/// photon method within [`PHOTON_BIAS`]).
fn agrees(entry: &AlgorithmEntry, z: f64, rel: f64, detail: String) -> Result<String, String> {
    let tol = if biased(entry) { PHOTON_BIAS } else { ROUNDING };
    if z.abs() < 4.0 || rel.abs() < tol { Ok(detail) } else { Err(detail) }
}

/// A relative difference this small is single-precision rounding, not an error of the renderer.
/// Paired renders of the same seed at two scales take the same paths, so their block differences
/// can be as small as the rounding itself, and a scale that is not a power of two rounds every
/// product a little differently: in `lt`'s room the means of scales 1 and 10⁴ differ by 1.2·10⁻⁷
/// with z near −8. The errors these cases look for (light lost to self-intersection or leaks)
/// are orders of magnitude larger.
const ROUNDING: f64 = 1e-5;

/// The bias a photon method may show in a 32 × 32 stress render with the small photon settings.
const PHOTON_BIAS: f64 = 0.05;

fn outcome(case: &str, entry: &AlgorithmEntry, r: Result<String, String>) -> Outcome {
    match r {
        Ok(detail) => Outcome { case: case.into(), algo: entry.name.into(), passed: true, detail },
        Err(detail) => Outcome { case: case.into(), algo: entry.name.into(), passed: false, detail },
    }
}

/// Scale and translation invariance: the room at scales 1e-4 … 1e4, and at scale 1 moved 1e4 away
/// from the origin, gives the image of scale 1 up to noise.
#[must_use]
pub fn scale_cases(entries: &[&AlgorithmEntry], spp: u32) -> Vec<Outcome> {
    let mut out = Vec::new();
    for entry in entries {
        let base = match scene(&room(1.0, [0.0; 3], "", ""), "room-1.toml") {
            Ok(s) => run(&s, entry, spp * noisy(entry), 2, small_photons()).0,
            Err(e) => {
                out.push(outcome("scale", entry, Err(e)));
                continue;
            }
        };
        for (label, s, offset) in [("scale 1e-4", 1e-4, [0.0; 3]), ("scale 1e-2", 1e-2, [0.0; 3]), ("scale 1e2", 1e2, [0.0; 3]), ("scale 1e4", 1e4, [0.0; 3]), ("moved 1e4 away", 1.0, [1e4, -2e4, 5e3])] {
            let r = scene(&room(s, offset, "", ""), "room.toml").and_then(|sc| {
                let (img, rej) = run(&sc, entry, spp * noisy(entry), 2, small_photons());
                invariants(&img, rej)?;
                let (z, rel) = paired_z(&img, &base)?;
                agrees(entry, z, rel, format!("z = {z:+.2}, mean differs by {rel:+.1e}, rejected {rej:.1e}"))
            });
            out.push(outcome(label, entry, r));
        }
    }
    out
}

/// A furnace whose diffuse sphere (albedo 1) fills the whole view: every pixel is 1, and every
/// algorithm, light tracing included, can render it.
#[must_use]
pub fn diffuse_furnace() -> String {
    furnace(1.5, "", "").replace("position = [0, -4, 0]", "position = [-1.1, -4, 0]").replace("look_at = [0, 0, 0]", "look_at = [-1.1, 0, 0]").replace("fov = 50", "fov = 8")
}

/// The white furnace: every algorithm returns the environment's radiance (1). Light tracing
/// cannot see mirrors, glass or the background directly (the lecture's quiz 1), so it is checked
/// on the furnace whose diffuse sphere fills the view, and must stay below 1 on the full one.
#[must_use]
pub fn furnace_cases(entries: &[&AlgorithmEntry], spp: u32) -> Vec<Outcome> {
    let mut out = Vec::new();
    for entry in entries {
        let r = scene(&diffuse_furnace(), "furnace-diffuse.toml").and_then(|sc| {
            // The visible cap of the sphere is small: the light-path methods need twice the
            // iterations, and merging a wider radius.
            let photons = small_photons().with("merge-radius", 0.05);
            let (img, rej) = run(&sc, entry, spp * noisy(entry) * if matches!(entry.name, "lt" | "bpm") { 2 } else { 1 }, 3, photons);
            invariants(&img, rej)?;
            let (z, rel) = z_against(&img, 1.0)?;
            agrees(entry, z, rel, format!("mean {:.4} (z = {z:+.2}), rejected {rej:.1e}", 1.0 + rel))
        });
        out.push(outcome("white furnace, diffuse sphere filling the view", entry, r));
        let r = scene(&furnace(1.5, "", ""), "furnace.toml").and_then(|sc| {
            let (img, rej) = run(&sc, entry, spp * noisy(entry), 3, small_photons());
            invariants(&img, rej)?;
            if entry.name == "lt" {
                return at_most_one(&img, "mirror, glass and background seen directly are black");
            }
            let (z, rel) = z_against(&img, 1.0)?;
            agrees(entry, z, rel, format!("mean {:.4} (z = {z:+.2}), rejected {rej:.1e}", 1.0 + rel))
        });
        out.push(outcome("white furnace with mirror and glass", entry, r));
    }
    out
}

/// Indices of refraction from 1.0001 to 4, and glass seen from the denser side (η < 1): the
/// furnace stays at 1 (the interface neither creates nor loses energy, total internal reflection
/// included).
#[must_use]
pub fn ior_cases(entries: &[&AlgorithmEntry], spp: u32) -> Vec<Outcome> {
    let mut out = Vec::new();
    let bubble = "[materials.bubble]\ntype = \"dielectric\"\nior = 1.0\nior_outside = 1.5\n\n";
    let bubble_obj = "[[objects]]\ntype = \"sphere\"\ncentre = [1.1, 0, 0]\nradius = 0.2\nmaterial = \"bubble\"\n\n";
    for entry in entries {
        for (label, ior, mats, objs) in [("IOR 1.0001", 1.0001, "", ""), ("IOR 1.33", 1.33, "", ""), ("IOR 4", 4.0, "", ""), ("air bubble in glass (eta < 1)", 1.5, bubble, bubble_obj)] {
            let r = scene(&furnace(ior, mats, objs), "furnace-ior.toml").and_then(|sc| {
                let (img, rej) = run(&sc, entry, spp * noisy(entry), 4, small_photons());
                invariants(&img, rej)?;
                if entry.name == "lt" {
                    return at_most_one(&img, "glass seen directly is black");
                }
                let (z, rel) = z_against(&img, 1.0)?;
                agrees(entry, z, rel, format!("mean {:.4} (z = {z:+.2}), rejected {rej:.1e}", 1.0 + rel))
            });
            out.push(outcome(label, entry, r));
        }
    }
    out
}

/// Degenerate input: zero-area and needle triangles, coincident surfaces, zero-power lights (an
/// emitting triangle and a point light), a
/// very glossy Phong surface (exponent 10⁴), the camera inside a sphere. Only the invariants are
/// claimed, and, in the furnace, that no passive surface returns more than the environment.
#[must_use]
pub fn degenerate_cases(entries: &[&AlgorithmEntry], spp: u32) -> Vec<Outcome> {
    let mut out = Vec::new();
    let mats = "[materials.sharp]\ntype = \"phong\"\ndiffuse = [0, 0, 0]\nspecular = [1, 1, 1]\nexponent = 10000\n\n[materials.dark]\ntype = \"diffuse\"\nalbedo = [0, 0, 0]\n\n";
    let objs = concat!(
        // A zero-area triangle, a needle, two coincident quads, a zero-power emitter.
        "[[objects]]\ntype = \"triangles\"\nmaterial = \"white\"\npositions = [[0, -1, 0.8], [0.5, -1, 0.8], [1, -1, 0.8]]\nindices = [[0, 1, 2]]\n\n",
        "[[objects]]\ntype = \"triangles\"\nmaterial = \"white\"\npositions = [[-1, -1, -0.8], [1, -1, -0.8], [0, -1, -0.7999999]]\nindices = [[0, 1, 2]]\n\n",
        "[[objects]]\ntype = \"triangles\"\nmaterial = \"sharp\"\npositions = [[-2, -2, -0.6], [2, -2, -0.6], [2, 2, -0.6], [-2, 2, -0.6]]\nindices = [[0, 1, 2], [0, 2, 3]]\n\n",
        "[[objects]]\ntype = \"triangles\"\nmaterial = \"white\"\npositions = [[-2, -2, -0.6], [2, -2, -0.6], [2, 2, -0.6], [-2, 2, -0.6]]\nindices = [[0, 1, 2], [0, 2, 3]]\n\n",
        "[[objects]]\ntype = \"triangles\"\nmaterial = \"dark\"\nemission = [0, 0, 0]\npositions = [[-0.2, 1, 1], [0.2, 1, 1], [0, 1, 1.2]]\nindices = [[0, 1, 2]]\n\n",
        // A point light of zero power.
        "[[lights]]\ntype = \"point\"\nposition = [0, 0, 1.5]\nintensity = [0, 0, 0]\n\n",
    );
    for entry in entries {
        let r = scene(&furnace(1.5, mats, objs), "degenerate.toml").and_then(|sc| {
            let (img, rej) = run(&sc, entry, spp, 5, small_photons());
            invariants(&img, rej)?;
            // The image has structure (the plane hides half the environment), so no z-test.
            at_most_one(&img, &format!("rejected {rej:.1e}"))
        });
        out.push(outcome("degenerate triangles, coincident faces, zero-power lights, Phong 1e4", entry, r));
    }
    // The camera inside a glass sphere of index 1.5 in the furnace: radiance inside a medium of
    // index n is n² times that outside (Veach 1997, §5.2: L/η² is what is conserved), so the
    // camera-side methods must see 2.25 everywhere. Light tracing sees nothing (every connection
    // to the pinhole crosses the glass: quiz 1's reason); the rest must stay below 2.25.
    let inside = "[[objects]]\ntype = \"sphere\"\ncentre = [0, -4, 0]\nradius = 0.3\nmaterial = \"glass\"\n\n";
    for entry in entries {
        let r = scene(&furnace(1.5, "", inside), "inside.toml").and_then(|sc| {
            let (img, rej) = run(&sc, entry, spp, 5, small_photons());
            invariants(&img, rej)?;
            let (z, rel) = z_against(&img, 2.25)?;
            let mean = 2.25 * (1.0 + rel);
            match entry.name {
                "pt" | "bdpt" => {
                    let detail = format!("mean {mean:.4}, expected 2.25 (z = {z:+.2}), rejected {rej:.1e}");
                    if z.abs() < 4.0 { Ok(detail) } else { Err(detail) }
                }
                "lt" => {
                    let detail = format!("mean {mean:.2e}, expected 0");
                    if mean == 0.0 { Ok(detail) } else { Err(detail) }
                }
                _ => {
                    let detail = format!("mean {mean:.4}, at most 2.25 (z = {z:+.2}), rejected {rej:.1e}");
                    if z < 4.0 || rel < PHOTON_BIAS { Ok(detail) } else { Err(detail) }
                }
            }
        });
        out.push(outcome("camera inside a glass sphere", entry, r));
    }
    out
}

/// Tiny and huge photon and merging radii: the photon methods keep the invariants.
#[must_use]
pub fn radius_cases(entries: &[&AlgorithmEntry], spp: u32) -> Vec<Outcome> {
    let mut out = Vec::new();
    for entry in entries.iter().filter(|e| biased(e)) {
        for (label, r) in [("radius 1e-6", 1e-6f32), ("radius 10", 10.0)] {
            let photons = small_photons().with("max-radius", r).with("merge-radius", r);
            // Only the invariants are claimed: two iterations suffice (a radius of 10 makes every
            // query return every photon).
            let res = scene(&room(1.0, [0.0; 3], "", ""), "room.toml").map(|sc| run(&sc, entry, spp.min(2), 6, photons)).and_then(|(img, rej)| {
                invariants(&img, rej)?;
                Ok(format!("finite and non-negative, rejected {rej:.1e}"))
            });
            out.push(outcome(label, entry, res));
        }
    }
    out
}

/// The sampling routines at the poles of their domains (u → 0, u → 1): unit, finite directions
/// with finite positive densities.
#[must_use]
pub fn sampling_cases() -> Vec<Outcome> {
    let edge = [0.0f32, 1e-7, 0.5, 1.0 - 1e-7, 1.0 - f32::EPSILON / 2.0];
    let mut bad = Vec::new();
    let mut n = 0;
    for &a in &edge {
        for &b in &edge {
            let u = Vec2::new(a, b);
            n += 1;
            let unit = |v: Vec3A| v.is_finite() && (v.length() - 1.0).abs() < 1e-4;
            let h = sample_cos_hemisphere(u);
            if !unit(h) || !(h.z >= 0.0) || !cos_hemisphere_pdf(h.z).is_finite() {
                bad.push(format!("cosine hemisphere at {u}: {h}"));
            }
            let s = sample_uniform_sphere(u);
            if !unit(s) {
                bad.push(format!("uniform sphere at {u}: {s}"));
            }
            let d = sample_uniform_disk(u);
            if !d.is_finite() || d.length() > 1.0 + 1e-6 {
                bad.push(format!("disk at {u}: {d}"));
            }
            let t = sample_uniform_triangle(u);
            if !t.is_finite() || t.x < 0.0 || t.y < 0.0 || t.x + t.y > 1.0 + 1e-6 {
                bad.push(format!("triangle at {u}: {t}"));
            }
            for e in [1.0f32, 90.0, 1e4] {
                let l = sample_phong_lobe(u, e);
                if !unit(l) || !phong_lobe_pdf(l.z, e).is_finite() {
                    bad.push(format!("Phong lobe n = {e} at {u}: {l}"));
                }
            }
        }
    }
    let detail = if bad.is_empty() { format!("{n} corner samples of 8 routines, all unit and finite") } else { bad.join("; ") };
    vec![Outcome { case: "sampling at u = 0 and u → 1".into(), algo: "-".into(), passed: bad.is_empty(), detail }]
}

/// Grazing rays: inside the closed room, at scales 1e-4, 1 and 1e4 and moved far from the origin,
/// rays in random directions and rays nearly parallel to a wall, started just off it (so they run
/// along the wall and across its edges and the corners), must all hit a wall: a miss is light
/// leaking through a closed mesh.
#[must_use]
pub fn grazing_cases() -> Vec<Outcome> {
    use crate::geometry::Ray;
    use crate::rng::Rng;
    let mut out = Vec::new();
    for (label, s, offset) in [("grazing rays, scale 1e-4", 1e-4, [0.0; 3]), ("grazing rays, scale 1", 1.0, [0.0; 3]), ("grazing rays, scale 1e4", 1e4, [0.0; 3]), ("grazing rays, moved 1e4 away", 1.0, [1e4, -2e4, 5e3])] {
        let sc = match scene(&room(s, offset, "", ""), "room.toml") {
            Ok(sc) => sc,
            Err(e) => {
                out.push(Outcome { case: label.into(), algo: "-".into(), passed: false, detail: e });
                continue;
            }
        };
        let centre = Vec3A::new(offset[0] as f32, offset[1] as f32, offset[2] as f32);
        let half = s as f32;
        let mut rng = Rng::new(17, 3);
        let (mut misses, n) = (0u32, 40_000u32);
        for i in 0..n {
            let (o, d) = if i % 2 == 0 {
                // Anywhere inside, any direction.
                let o = centre + (Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * 1.98 - 0.99) * half;
                (o, sample_uniform_sphere(rng.uniform2()))
            } else {
                // Just inside a wall, within 1e-3 rad of its plane: 1e-5 of the half-size in, or
                // 4 float steps of the coordinates where those are coarser (far from the origin),
                // so that the origin is inside the room as a float.
                let axis = (rng.uniform() * 3.0) as usize % 3;
                let side = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                let mut p = Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * 1.98 - 0.99;
                let inset = (1e-5 * half).max((centre.abs().max_element() + half) * 4.0 * f32::EPSILON);
                p[axis] = side * (1.0 - inset / half);
                let phi = rng.uniform() * std::f32::consts::TAU;
                let mut d = Vec3A::new(phi.cos(), phi.sin(), 0.0);
                // Rotate the in-plane direction into the wall's plane and tilt it by up to 1e-3.
                d = match axis {
                    0 => Vec3A::new(0.0, d.x, d.y),
                    1 => Vec3A::new(d.x, 0.0, d.y),
                    _ => d,
                };
                d[axis] = (rng.uniform() * 2.0 - 1.0) * 1e-3;
                (centre + p * half, unit(d))
            };
            if sc.intersect(&Ray::new(o, d)).is_none() {
                misses += 1;
            }
        }
        out.push(Outcome { case: label.into(), algo: "-".into(), passed: misses == 0, detail: format!("{misses} of {n} rays from inside left the closed room") });
    }
    out
}

/// Every case for `entries`, `spp` iterations each.
#[must_use]
pub fn all(entries: &[&AlgorithmEntry], spp: u32) -> Vec<Outcome> {
    let mut out = sampling_cases();
    out.extend(grazing_cases());
    out.extend(furnace_cases(entries, spp));
    out.extend(ior_cases(entries, spp));
    out.extend(scale_cases(entries, spp));
    out.extend(degenerate_cases(entries, spp));
    out.extend(radius_cases(entries, spp));
    out
}

/// The table `cesta stress` prints.
#[must_use]
pub fn table(outcomes: &[Outcome]) -> String {
    let mut s = format!("{:52} {:10} {:6} {}\n", "case", "algorithm", "result", "numbers");
    for o in outcomes {
        s += &format!("{:52} {:10} {:6} {}\n", o.case, o.algo, if o.passed { "pass" } else { "FAIL" }, o.detail);
    }
    let failed = outcomes.iter().filter(|o| !o.passed).count();
    s += &format!("{} cases, {} passed, {failed} failed\n", outcomes.len(), outcomes.len() - failed);
    s
}
