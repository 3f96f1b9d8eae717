//! # Chapter 9 — robust photon mapping: merge everywhere, weight by MIS (`--algo bpm`)
//!
//! What it adds: an answer to the question chapters 7 and 8 leave open — *at which camera vertex
//! should the photon map be read?* Final gathering (chapter 7) reads it one diffuse bounce after
//! the first diffuse vertex and follows glossy surfaces by a heuristic; progressive photon mapping
//! (chapter 8) reads it at the first non-specular vertex. On a glossy surface both are wrong in
//! one direction: read there, a sharp lobe sees the photons' blur; traced through, a wide lobe
//! is noisy. Vorba & Křivánek (2011, "Bidirectional photon mapping", CESCG; Vorba's thesis 2011)
//! read it at *every* non-specular camera vertex z_1, z_2, … and combine the estimates by multiple
//! importance sampling, as BDPT combines its connections (chapter 3).
//!
//! Seen as sampling a whole path, a merge at camera vertex z_j joins a camera subpath z_0 … z_j to
//! a light subpath y_0 … y_i whose last vertex landed within r of z_j. Its density is the two
//! subpaths' densities times the probability that y_i lands in the disc, ≈ π r² p(y_i) (Georgiev et
//! al. 2012, §4: the "vertex merging" technique). The same path has one such technique for every
//! non-specular vertex it has, and the ratios of their densities are exactly the `d_vm` sums the
//! subpaths of chapter 3 carry — the recursion (34)–(36) of Georgiev's "Implementing VCM" report
//! with the connection terms switched off (`vc_weight = 0`). So this chapter needs no new MIS
//! machinery: only the store of light vertices and the merge.
//!
//! One iteration:
//! 1. trace one light subpath per pixel (chapter 3's [`trace_light_subpath`]), and keep all their
//!    non-specular vertices — the photons, now with their MIS sums ([`LightVertices`]);
//! 2. put them in a search structure (chapter 5's hash grid, or with `--kd-tree` its kd-tree) for
//!    this iteration's radius r_i (chapter 8's Knaus–Zwicker schedule, r_1 = `--merge-radius` ×
//!    the scene's radius, [`merge_radius2`]);
//! 3. trace one camera subpath per pixel; at each non-specular vertex merge with every light vertex
//!    within r_i ([`LightVertices::merge`], weights tech. rep. (37)–(39)). A camera subpath that
//!    reaches an emitter through mirrors and glass only (E S* L) adds its emission with weight 1:
//!    no merge can make such a path. Any other emitter hit is left out; the merges cover it.
//!
//! Chapter 10 adds BDPT's connections to exactly this (`vcm --no-connections` is this estimator,
//! and a test checks it image for image).
//!
//! Run it (the chapter's figure: direct visualisation, final gathering and this, side by side):
//! ```text
//! cargo run --release -- render scenes/cornell-small-spheres-point.toml --algo bpm --spp 64 --out bpm.png
//! cargo run --release -- montage scenes/cornell-small-spheres-point.toml --algos pm-direct,pm,bpm --time 20 --out glossy.png
//! ```

use crate::bsdf::{Bsdf, Mode};
use crate::chapters::bdpt::{extend, trace_light_subpath, MisContext, PathVertex, SubpathMis};
use crate::chapters::kdtree::{HashGrid, KdTree, Located};
use crate::chapters::photons::Photon;
use crate::chapters::ppm::{radius2_schedule, ALPHA};
use crate::film::Frame;
use crate::geometry::Ray;
use crate::render::{for_each_pixel_splatting, map_light_paths, Algorithm, AlgorithmEntry, Settings, Splats, LIGHT_BLOCK, MAX_PATH_LENGTH};
use crate::rng::Rng;
use crate::scene::{Intersection, Scene};
use crate::record::{self, Join};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

pub const ENTRY: AlgorithmEntry = AlgorithmEntry {
    name: "bpm",
    chapter: "09-robust-photon-mapping",
    summary: "bidirectional photon mapping: a merge at every camera vertex, combined by MIS",
    new: |scene, settings| Box::new(Bpm { hittable_lights: scene.info.has_hittable_lights(), kd_tree: settings.photons.kd_tree, light_subpaths: scene.info.light_paths_contribute() }),
};

/// r_i² of iteration `iteration` (0-based): the Knaus–Zwicker schedule from r_1 = `--merge-radius`
/// × the scene's bounding-sphere radius.
#[must_use]
pub fn merge_radius2(scene: &Scene, settings: &Settings, iteration: u32) -> f32 {
    let r1 = settings.photons.merge_radius * scene.bound_radius;
    radius2_schedule(r1 * r1, iteration + 1, ALPHA)
}

// ---------------------------------------------------------------------------------------------
// The light vertices of an iteration
// ---------------------------------------------------------------------------------------------

/// What a merge reads of a light vertex, packed into 32 bytes, two to a cache line: the hash grid
/// stores these themselves, in cell order, so a query reads its candidates from consecutive memory
/// rather than each from the path store. A query reads some 40 candidates' positions to accept two
/// or three of them, so the size of a record sets the speed of merging: unpacked, at 48 bytes,
/// BPM took about 15 % longer. The position and the MIS sums are kept exactly; the direction and
/// the throughput are packed to well below the noise of any estimate ([`pack_direction`],
/// [`pack_throughput`]).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub struct MergeVertex {
    pub position: Vec3,
    pub d_vcm: f32,
    pub d_vm: f32,
    /// Direction toward the previous vertex of the light subpath, octahedral.
    wo: [u16; 2],
    /// The throughput and the subpath's length ([`pack_throughput`]).
    beta_length: u64,
}

const _: () = assert!(std::mem::size_of::<MergeVertex>() == 32);

/// The longest light subpath (in segments) a [`MergeVertex`] records, in 14 bits: the engine's
/// longest path, so every length is kept exactly.
pub const MAX_MERGE_LENGTH: u32 = MAX_PATH_LENGTH;
const _: () = assert!(MAX_MERGE_LENGTH < 1 << 14);

impl MergeVertex {
    fn of(v: &PathVertex) -> Self {
        MergeVertex { position: v.hit.p, d_vcm: v.mis.d_vcm, d_vm: v.mis.d_vm, wo: pack_direction(v.hit.wo), beta_length: pack_throughput(v.beta, v.length) }
    }

    /// Direction toward the previous vertex of the light subpath (unit length).
    #[must_use]
    pub fn wo(&self) -> Vec3 {
        unpack_direction(self.wo)
    }

    /// Throughput of the light subpath up to here.
    #[must_use]
    pub fn beta(&self) -> Vec3 {
        unpack_throughput(self.beta_length)
    }

    /// Segments from the light to this vertex.
    #[must_use]
    pub fn length(&self) -> u32 {
        (self.beta_length >> 50) as u32
    }
}

impl Located for MergeVertex {
    #[inline]
    fn location(&self) -> Vec3 {
        self.position
    }
}

/// A unit vector in 2 × 16 bits: the octahedral map (Cigolle et al. 2014, "A Survey of Efficient
/// Representations for Independent Unit Vectors", JCGT 3(2), §3.1) — project onto the octahedron
/// |x| + |y| + |z| = 1, fold the lower half over the upper, and quantise the square. The angular
/// error is below 10⁻⁴ rad (`packed_records_round_trip`).
#[must_use]
pub fn pack_direction(v: Vec3) -> [u16; 2] {
    let sign = |a: f32| if a >= 0.0 { 1.0 } else { -1.0 };
    let p = Vec2::new(v.x, v.y) / (v.x.abs() + v.y.abs() + v.z.abs());
    let p = if v.z < 0.0 { Vec2::new((1.0 - p.y.abs()) * sign(p.x), (1.0 - p.x.abs()) * sign(p.y)) } else { p };
    let q = |a: f32| ((a * 0.5 + 0.5) * 65535.0).round().clamp(0.0, 65535.0) as u16;
    [q(p.x), q(p.y)]
}

/// The inverse of [`pack_direction`].
#[must_use]
pub fn unpack_direction(e: [u16; 2]) -> Vec3 {
    let sign = |a: f32| if a >= 0.0 { 1.0 } else { -1.0 };
    let (x, y) = (f32::from(e[0]) / 65535.0 * 2.0 - 1.0, f32::from(e[1]) / 65535.0 * 2.0 - 1.0);
    let z = 1.0 - x.abs() - y.abs();
    let v = if z < 0.0 { Vec3::new((1.0 - y.abs()) * sign(x), (1.0 - x.abs()) * sign(y), z) } else { Vec3::new(x, y, z) };
    v.normalize()
}

/// A throughput (three non-negative channels) and a length in 64 bits: three 14-bit mantissas
/// sharing an 8-bit exponent (as Ward's RGBE shares one among 8-bit mantissas), then the length
/// in 14 bits (at most [`MAX_MERGE_LENGTH`]). The largest channel keeps a relative precision of
/// 2⁻¹⁴, the others the same absolute precision; throughputs below 2⁻¹⁰⁰ are stored as zero. A
/// throughput that is not finite and non-negative (a defect upstream) comes back as NaN, so that
/// what it adds is rejected and counted by the film as it was before packing.
#[must_use]
pub fn pack_throughput(beta: Vec3, length: u32) -> u64 {
    const BITS: u32 = 14;
    let length = u64::from(length.min(MAX_MERGE_LENGTH)) << 50;
    let m = beta.max_element();
    // Exponent field 255 marks an invalid throughput; valid ones stay below 2^127 (field ≤ 254).
    if !(beta.is_finite() && beta.min_element() >= 0.0 && m < 2f32.powi(127)) {
        return 0xff << (3 * BITS) | length;
    }
    if m < (-100.0f32).exp2() {
        return length;
    }
    // m in [2^(e−1), 2^e): the mantissas are the channels in units of 2^(e − 14).
    let e = ((m.to_bits() >> 23) & 0xff) as i32 - 126;
    let scale = f32::from_bits(((BITS as i32 - e + 127) as u32) << 23);
    let q = |c: f32| u64::from(((c * scale).round() as u32).min((1 << BITS) - 1));
    q(beta.x) | q(beta.y) << BITS | q(beta.z) << (2 * BITS) | ((e + 127) as u64) << (3 * BITS) | length
}

/// The throughput of [`pack_throughput`]'s 64 bits.
#[must_use]
pub fn unpack_throughput(bits: u64) -> Vec3 {
    const BITS: u32 = 14;
    let e = ((bits >> (3 * BITS)) & 0xff) as u32;
    match e {
        0 => Vec3::ZERO,
        255 => Vec3::NAN,
        _ => {
            // 2^(e − 127 − 14), e ≥ 27 for the smallest throughput kept.
            let scale = f32::from_bits((e - BITS) << 23);
            let m = |k: u32| ((bits >> (k * BITS)) & ((1 << BITS) - 1)) as f32;
            Vec3::new(m(0), m(1), m(2)) * scale
        }
    }
}

/// A search structure over the light vertices: the hash grid holds [`MergeVertex`] records in
/// cell order; the kd-tree holds photon records (chapter 4) whose flux bytes index `records`.
enum Search {
    Tree(KdTree, Vec<MergeVertex>),
    Grid(HashGrid<MergeVertex>),
}

/// The light subpaths of one block of [`LIGHT_BLOCK`] paths, as they are traced: their
/// vertices back to back (if kept) and their merge records.
#[derive(Default)]
struct Block {
    vertices: Vec<PathVertex>,
    /// Path k of the block is `vertices[starts[k] .. starts[k + 1]]`.
    starts: Vec<u32>,
    records: Vec<MergeVertex>,
}

/// The light subpaths of one iteration: each path's non-specular vertices (kept only if asked:
/// VCM connects to them, BPM does not), and a search structure over all of them for the
/// iteration's radius.
pub struct LightVertices {
    /// The paths, block by block (none unless kept).
    blocks: Vec<Block>,
    search: Option<Search>,
    /// The squared merging radius r_i².
    pub r2: f32,
}

impl LightVertices {
    /// Traces `paths` light subpaths in parallel, path `i` with its own random stream, by
    /// `trace(rng, vertices, splats)`, which pushes the path's vertices (and may splat, as VCM's
    /// t = 1 techniques do). Keeps the vertices by path if `keep_paths`; if `search`, builds the
    /// search structure for radius² `r2` — the hash grid, or with `kd_tree` chapter 5's kd-tree.
    #[allow(clippy::too_many_arguments)]
    pub fn trace(
        settings: &Settings,
        iteration: u32,
        paths: u64,
        frame: &mut Frame,
        r2: f32,
        (keep_paths, search, kd_tree): (bool, bool, bool),
        trace: impl Fn(&mut Rng, &mut Vec<PathVertex>, &mut Splats) + Sync,
    ) -> Self {
        // Each block of paths stores into its own buffers, in path order: no lock, no allocation
        // per path, and the same store for every thread count.
        let mut blocks = map_light_paths(settings, iteration, paths, frame, Block::default, |i, rng, splats, block| {
            // The path is traced onto the end of the block's vertices, and dropped from there
            // again unless the paths are kept.
            let start = block.vertices.len();
            trace(rng, &mut block.vertices, splats);
            if search {
                block.records.extend(block.vertices[start..].iter().map(MergeVertex::of));
            }
            if keep_paths {
                block.starts.push(start as u32);
            } else {
                block.vertices.truncate(start);
            }
            if (i + 1) % LIGHT_BLOCK == 0 || i + 1 == paths {
                // The block's last path: give back what its buffers' doubling left spare.
                block.vertices.shrink_to_fit();
                block.records.shrink_to_fit();
            }
        });
        let search = search.then(|| {
            let mut records = Vec::with_capacity(blocks.iter().map(|b| b.records.len()).sum());
            for b in &mut blocks {
                records.extend_from_slice(&b.records);
                b.records = Vec::new();
            }
            if kd_tree {
                let photons: Vec<Photon> = records
                    .iter()
                    .enumerate()
                    .map(|(i, v)| Photon { position: v.position.to_array(), dir: [0; 2], flux: (i as u32).to_le_bytes(), axis: Photon::NO_AXIS, segments: 0 })
                    .collect();
                Search::Tree(KdTree::build(photons), records)
            } else {
                // Cells of side 4r: every query has the full radius, and reading 3.4 buckets
                // instead of 8 outweighs twice the candidates (`HashGrid::with_cells`).
                let r = r2.sqrt();
                Search::Grid(HashGrid::with_cells(&records, r, 4.0 * r))
            }
        });
        if keep_paths {
            for b in &mut blocks {
                b.starts.push(b.vertices.len() as u32);
            }
        } else {
            blocks.clear();
        }
        LightVertices { blocks, search, r2 }
    }

    /// The stored vertices of light path `i`, in order of length (none unless kept).
    #[must_use]
    pub fn path(&self, i: usize) -> &[PathVertex] {
        let (b, k) = (i / LIGHT_BLOCK as usize, i % LIGHT_BLOCK as usize);
        let Some(block) = self.blocks.get(b) else { return &[] };
        match (block.starts.get(k), block.starts.get(k + 1)) {
            (Some(&start), Some(&end)) => &block.vertices[start as usize..end as usize],
            _ => &[],
        }
    }

    /// Vertex merging at camera vertex z_j (`hit`, with `bsdf`, survival probability `q` and MIS
    /// sums `mis`): every light vertex y_i within r of it, of any path, with i + j ≤ `max`
    /// segments, MIS-weighted (tech. rep. (37)–(39)) and normalised by 1/(π r² N_light). Returns the
    /// estimate times the camera subpath's throughput `beta`, as the film receives it.
    #[must_use]
    #[allow(clippy::too_many_arguments)]
    pub fn merge(&self, ctx: &MisContext, hit: &Intersection, bsdf: &Bsdf, mis: &SubpathMis, j: u32, q: f32, beta: Vec3, max: u32) -> Vec3 {
        let Some(search) = &self.search else { return Vec3::ZERO };
        let h = ctx.heuristic;
        let ns = bsdf.shading_normal();
        let mut sum = Vec3::ZERO;
        let norm = PI * self.r2 * ctx.light_paths;
        let mut visit = |y: &MergeVertex| {
            if y.length() + j > max {
                return;
            }
            // The light vertex's incoming direction, evaluated at the camera vertex: the photon's
            // reflected flux f_r Φ / |cos| (the cosine is in the photon's density, not its flux).
            let wi = y.wo();
            let cos = wi.dot(ns).abs();
            if cos <= 0.0 {
                return;
            }
            let e = bsdf.eval(wi, Mode::Radiance);
            if e.f_cos.max_element() <= 0.0 {
                return;
            }
            // tech. rep. (38): the techniques on the light side of this merge (connections, then
            // merges at y_{i−1}, …); (39) on the camera side; (37) the weight.
            let w_light = y.d_vcm * ctx.vc_weight + y.d_vm * h.mis(q * e.pdf_w);
            let w_camera = mis.d_vcm * ctx.vc_weight + mis.d_vm * h.mis(q * e.pdf_rev_w);
            let w = 1.0 / (w_light + 1.0 + w_camera);
            let y_beta = y.beta();
            sum += y_beta * e.f_cos * (w / cos);
            record::camera_join(Join::Merge, y.length() + 1, j + 1, y.position, hit.p, None, w, beta * y_beta * e.f_cos * (w / (cos * norm)));
        };
        match search {
            Search::Tree(t, records) => t.within(hit.p, self.r2, |p, _| visit(&records[u32::from_le_bytes(p.flux) as usize])),
            Search::Grid(g) => g.within(hit.p, |y, _| visit(y)),
        }
        beta * (sum / norm)
    }
}

// ---------------------------------------------------------------------------------------------
// The algorithm
// ---------------------------------------------------------------------------------------------

pub struct Bpm {
    /// The scene has emitters a ray can hit (else E S* L paths are not looked for).
    pub hittable_lights: bool,
    /// Search with the kd-tree instead of the hash grid.
    pub kd_tree: bool,
    /// Light subpaths traced: off where none could be merged (`SceneInfo::light_paths_contribute`).
    pub light_subpaths: bool,
}

impl Bpm {
    /// The camera subpath of one pixel sample through `raster`, merging at every non-specular
    /// vertex with `lights`.
    fn camera_path(&self, scene: &Scene, settings: &Settings, ctx: &MisContext, lights: &LightVertices, raster: Vec2, rng: &mut Rng) -> Vec3 {
        let max = settings.max_length;
        let camera = &scene.camera;
        let dir = camera.direction(raster);
        let cos0 = dir.dot(camera.forward);
        let mut mis = ctx.camera_start(camera.plane_distance * camera.plane_distance / (cos0 * cos0 * cos0));
        let mut ray = Ray::new(camera.position, dir);
        let (mut beta, mut prev, mut l) = (Vec3::ONE, camera.position, Vec3::ZERO);
        // All vertices so far specular: an emitter reached now is seen by no merge.
        let mut specular = true;
        for j in 1..=max {
            let Some(hit) = scene.intersect(&ray) else {
                if let (Some(bg), true, true) = (scene.background, specular, self.hittable_lights) {
                    let value = beta * scene.lights[bg as usize].emitted(Vec3::ZERO, ray.d);
                    l += value;
                    record::background_hit(scene, bg, prev, ray.d, j + 1, 1.0, value);
                }
                break;
            };
            record::vertex(scene, record::Side::Camera, &hit);
            ctx.arrive(&mut mis, Some((hit.p - prev).length_squared()), hit.wo.dot(hit.ng).abs());
            if let (Some(li), true, true) = (hit.light(), specular, self.hittable_lights) {
                let value = beta * scene.lights[li as usize].emitted(hit.ng, hit.wo);
                l += value;
                record::emitter_hit(scene, li, &hit, j + 1, 1.0, value);
            }
            if j == max {
                break;
            }
            let Some(bsdf) = Bsdf::new(&scene.materials[hit.material as usize], hit.ng, hit.ns, hit.wo) else {
                break;
            };
            let q = bsdf.continuation();
            if q <= 0.0 {
                break;
            }
            if !bsdf.is_delta() {
                l += lights.merge(ctx, &hit, &bsdf, &mis, j, q, beta, max);
                specular = false;
            }
            let Some(next) = extend(ctx, &bsdf, &hit, q, Mode::Radiance, rng, &mut mis, &mut beta) else { break };
            prev = hit.p;
            ray = next;
        }
        l
    }
}

impl Algorithm for Bpm {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        let pixels = u64::from(frame.width * frame.height);
        let r2 = merge_radius2(scene, settings, iteration);
        // Merging only: η_VCM = π r² N_light (tech. rep. (20)) enters only the connection sums,
        // which this estimator never reads; vc_weight = 0 switches the connections off.
        let h = settings.heuristic;
        let ctx = MisContext { heuristic: h, light_paths: pixels as f32, vm_weight: h.mis(PI * r2 * pixels as f32), vc_weight: 0.0 };
        let max = settings.max_length;
        let lights = LightVertices::trace(settings, iteration, pixels, frame, r2, (false, true, self.kd_tree), |rng, v, _| {
            if self.light_subpaths {
                trace_light_subpath(scene, &ctx, max - 1, rng, |y, _| v.push(*y));
            }
        });
        for_each_pixel_splatting(settings, iteration, frame, || (), |px, rng, _, _| {
            let raster = px.as_vec2() + rng.uniform2();
            self.camera_path(scene, settings, &ctx, &lights, raster, rng)
        });
    }

    fn notes(&self) -> Vec<String> {
        let mut notes = vec!["merging radius shrinks per iteration (Knaus & Zwicker); consistent, not unbiased".to_string()];
        if !self.light_subpaths {
            notes.push("skipped light subpaths: no diffuse or glossy surface and no area light, so nothing can be merged".into());
        }
        notes
    }
}
