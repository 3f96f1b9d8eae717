//! The light vertices of chapter 9's iterations: how they are stored and searched. `bpm.rs` holds
//! the algorithm (the merge at a camera vertex, its MIS weights, the camera subpath); this file
//! the machinery that makes merging fast, which chapter 10 reuses:
//! - each light vertex a merge reads, packed into 32 bytes, two to a cache line ([`MergeVertex`]:
//!   an octahedral direction, a shared-exponent throughput);
//! - the light subpaths traced in parallel blocks, each into its own buffers ([`LightVertices::trace`]);
//! - the search structure over them: the engine's hash grid (`src/hashgrid.rs`), or chapter 5's
//!   kd-tree with `--kd-tree`.

use crate::chapters::kdtree::KdTree;
use crate::chapters::photons::Photon;
use crate::chapters::subpath::PathVertex;
use crate::film::Frame;
use crate::hashgrid::{HashGrid, Located};
use crate::math::unit;
use crate::render::{map_light_paths, Settings, Splats, LIGHT_BLOCK};
use crate::rng::Rng;
use glam::{Vec2, Vec3A};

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
    /// Where the vertex is, as three floats rather than a `Vec3A` (which takes 16 bytes).
    pub position: [f32; 3],
    pub d_vcm: f32,
    pub d_vm: f32,
    /// Direction toward the previous vertex of the light subpath, octahedral.
    wo: [u16; 2],
    /// The throughput and the subpath's length ([`pack_throughput`]).
    beta_length: u64,
}

const _: () = assert!(std::mem::size_of::<MergeVertex>() == 32);

/// The longest light subpath (in segments) a [`MergeVertex`] records, in 14 bits. Chapters 9 and
/// 10 render paths of at most this many segments (`bpm::merging_radius`), so every length is
/// kept exactly.
pub const MAX_MERGE_LENGTH: u32 = (1 << 14) - 1;

impl MergeVertex {
    /// Where the vertex is.
    #[must_use]
    #[inline]
    pub fn position(&self) -> Vec3A {
        Vec3A::from_array(self.position)
    }

    fn of(v: &PathVertex) -> Self {
        MergeVertex { position: v.hit.p.to_array(), d_vcm: v.mis.d_vcm, d_vm: v.mis.d_vm, wo: pack_direction(v.hit.wo), beta_length: pack_throughput(v.beta, v.length) }
    }

    /// Direction toward the previous vertex of the light subpath (unit length).
    #[must_use]
    pub fn wo(&self) -> Vec3A {
        unpack_direction(self.wo)
    }

    /// Throughput of the light subpath up to here.
    #[must_use]
    pub fn beta(&self) -> Vec3A {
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
    fn location(&self) -> Vec3A {
        self.position()
    }
}

/// A unit vector in 2 × 16 bits: the octahedral map (Cigolle et al. 2014, "A Survey of Efficient
/// Representations for Independent Unit Vectors", JCGT 3(2), §3.1) — project onto the octahedron
/// |x| + |y| + |z| = 1, fold the lower half over the upper, and quantise the square. The angular
/// error is below 10⁻⁴ rad (`packed_records_round_trip`).
#[must_use]
pub fn pack_direction(v: Vec3A) -> [u16; 2] {
    let sign = |a: f32| if a >= 0.0 { 1.0 } else { -1.0 };
    let p = Vec2::new(v.x, v.y) / (v.x.abs() + v.y.abs() + v.z.abs());
    let p = if v.z < 0.0 { Vec2::new((1.0 - p.y.abs()) * sign(p.x), (1.0 - p.x.abs()) * sign(p.y)) } else { p };
    let q = |a: f32| ((a * 0.5 + 0.5) * 65535.0).round().clamp(0.0, 65535.0) as u16;
    [q(p.x), q(p.y)]
}

/// The inverse of [`pack_direction`].
#[must_use]
pub fn unpack_direction(e: [u16; 2]) -> Vec3A {
    let sign = |a: f32| if a >= 0.0 { 1.0 } else { -1.0 };
    let (x, y) = (f32::from(e[0]) / 65535.0 * 2.0 - 1.0, f32::from(e[1]) / 65535.0 * 2.0 - 1.0);
    let z = 1.0 - x.abs() - y.abs();
    let v = if z < 0.0 { Vec3A::new((1.0 - y.abs()) * sign(x), (1.0 - x.abs()) * sign(y), z) } else { Vec3A::new(x, y, z) };
    unit(v)
}

/// A throughput (three non-negative channels) and a length in 64 bits: three 14-bit mantissas
/// sharing an 8-bit exponent (as Ward's RGBE shares one among 8-bit mantissas), then the length
/// in 14 bits (at most [`MAX_MERGE_LENGTH`]). The largest channel keeps a relative precision of
/// 2⁻¹⁴, the others the same absolute precision; throughputs below 2⁻¹⁰⁰ are stored as zero. A
/// throughput that is not finite and non-negative (a defect upstream) comes back as NaN, so that
/// what it adds is rejected and counted by the film as it was before packing.
#[must_use]
pub fn pack_throughput(beta: Vec3A, length: u32) -> u64 {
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
pub fn unpack_throughput(bits: u64) -> Vec3A {
    const BITS: u32 = 14;
    let e = ((bits >> (3 * BITS)) & 0xff) as u32;
    match e {
        0 => Vec3A::ZERO,
        255 => Vec3A::NAN,
        _ => {
            // 2^(e − 127 − 14), e ≥ 27 for the smallest throughput kept.
            let scale = f32::from_bits((e - BITS) << 23);
            let m = |k: u32| ((bits >> (k * BITS)) & ((1 << BITS) - 1)) as f32;
            Vec3A::new(m(0), m(1), m(2)) * scale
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
    /// The memory of `paths` light subpaths of at most `max_length` segments, in bytes, as
    /// [`LightVertices::trace`] stores them: each vertex packed for merging (with its place in the
    /// search structure) and, if `keep_paths`, whole. A path is counted with up to 4 vertices (most
    /// end sooner; the estimate is for refusing what cannot fit).
    #[must_use]
    pub fn memory(paths: u64, max_length: u32, keep_paths: bool) -> u64 {
        let kept = if keep_paths { std::mem::size_of::<PathVertex>() as u64 } else { 0 };
        paths * u64::from(max_length.min(4)) * (std::mem::size_of::<MergeVertex>() as u64 + 8 + kept)
    }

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
                    .map(|(i, v)| Photon { position: v.position, dir: [0; 2], flux: (i as u32).to_le_bytes(), axis: Photon::NO_AXIS, segments: 0 })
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

    /// Whether the vertices can be searched (a search structure was built).
    #[must_use]
    pub fn searchable(&self) -> bool {
        self.search.is_some()
    }

    /// Calls `f(y)` for every stored light vertex y within r of `x` (r² = [`LightVertices::r2`]).
    #[inline]
    pub fn within(&self, x: Vec3A, mut f: impl FnMut(&MergeVertex)) {
        match &self.search {
            Some(Search::Tree(t, records)) => t.within(x, self.r2, |p, _| f(&records[u32::from_le_bytes(p.flux) as usize])),
            Some(Search::Grid(g)) => g.within(x, |y, _| f(y)),
            None => {}
        }
    }
}
