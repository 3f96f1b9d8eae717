//! # Chapter 5 — the photon kd-tree
//!
//! What it adds: the search structure of the photon map (Bentley 1975; Jensen 2001, §6.3, "the
//! balanced kd-tree"). The radiance estimate of chapter 6 asks, for a point x, for the k photons
//! nearest to it; a linear scan over a million photons per query is hopeless, a kd-tree answers in
//! about O(k + log n).
//!
//! The tree is built once, after tracing, from the photon array itself:
//! - each node splits its photons along the axis of largest extent of their bounding box, through the
//!   median, and holds the median photon (the split axis goes into the photon's spare byte);
//! - the tree is *left-balanced* (every level full except the last, which is filled from the left),
//!   so it can be stored as a heap: node i has its children at 2i and 2i + 1 (1-based; node i is
//!   element i − 1 of the array), and a node needs no pointers at all. Everything happens in place
//!   in the photon array: the median partitioning (`select_nth_unstable`, in parallel for large
//!   subtrees), then a permutation from the partitioned order into heap order by following its
//!   cycles. Memory: exactly the 20-byte photons.
//!
//! Queries:
//! - [`KdTree::nearest`]: the k nearest photons within a maximum radius. A max-heap holds the best
//!   candidates found so far; once it holds k, its top (the k-th distance) shrinks the search radius,
//!   and a subtree on the far side of a splitting plane is visited only if the plane is closer than
//!   that (Jensen 2001, §6.3.2, `locate_photons`).
//! - [`KdTree::within`]: every photon within a fixed radius (for progressive photon mapping and VCM).
//!
//! For comparison, [`HashGrid`] is the structure SmallVCM merges with: photons sorted into cells of
//! a fixed size by a spatial hash. It answers a fixed-radius query by looking at (at most) 8 cells
//! and nothing else, but cannot answer "the k nearest". `cargo bench --bench kdtree` measures both.

use crate::chapters::photons::Photon;
use glam::Vec3;
use rayon::prelude::*;

/// A left-balanced kd-tree over photons, in heap order: node i (1-based) is `nodes[i − 1]`.
#[derive(Clone, Debug, Default)]
pub struct KdTree {
    nodes: Vec<Photon>,
}

/// Marks a photon as moved to its heap position during the in-place permutation.
const PLACED: u8 = 0x80;

/// Photons in a subtree below which the build no longer splits into parallel tasks.
const PARALLEL_BUILD: usize = 20_000;

/// The number of nodes in the left subtree of a left-balanced tree of `n` nodes.
#[must_use]
pub fn left_subtree_size(n: usize) -> usize {
    if n <= 1 {
        return 0;
    }
    let h = usize::BITS - 1 - n.leading_zeros(); // levels below the root
    let half = 1usize << (h - 1); // nodes of the last level under the left child, when full
    let last = n - ((1usize << h) - 1); // nodes on the last level
    (half - 1) + last.min(half)
}

impl KdTree {
    /// Builds the tree from `photons` (consumed; partitioned in place, then laid out as a heap).
    #[must_use]
    pub fn build(mut photons: Vec<Photon>) -> Self {
        partition(&mut photons);
        to_heap_order(&mut photons);
        photons.shrink_to_fit(); // the tracer's spare capacity: exactly 20 bytes per photon remain
        KdTree { nodes: photons }
    }

    #[must_use]
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The photons in heap order: node i is `photons()[i − 1]`.
    #[must_use]
    pub fn photons(&self) -> &[Photon] {
        &self.nodes
    }

    /// Bytes of memory the tree holds per photon (the photon array's capacity counts).
    #[must_use]
    pub fn bytes_per_photon(&self) -> f64 {
        (self.nodes.capacity() * std::mem::size_of::<Photon>()) as f64 / self.len().max(1) as f64
    }

    /// The (at most) `k` photons nearest to `x` within distance √`max_r2`, into `out` as
    /// (squared distance, photon), in no particular order. Returns the squared radius that bounds them:
    /// the k-th distance if k were found, else `max_r2`.
    pub fn nearest<'a>(&'a self, x: Vec3, k: usize, max_r2: f32, out: &mut Vec<(f32, &'a Photon)>) -> f32 {
        out.clear();
        if k == 0 || self.is_empty() {
            return max_r2;
        }
        let mut heap = MaxHeap { items: out, k };
        let mut r2 = max_r2;
        self.locate(1, x, &mut heap, &mut r2);
        r2
    }

    fn locate<'a>(&'a self, i: usize, x: Vec3, heap: &mut MaxHeap<'_, 'a>, r2: &mut f32) {
        let n = self.nodes.len();
        let p = &self.nodes[i - 1];
        let axis = p.axis as usize;
        let left = 2 * i;
        if left <= n && axis < 3 {
            // The side of the splitting plane x lies on first, then the other side if the plane is
            // nearer than the current search radius.
            let delta = x[axis] - p.position[axis];
            let (near, far) = if delta < 0.0 { (left, left + 1) } else { (left + 1, left) };
            if near <= n {
                self.locate(near, x, heap, r2);
            }
            if far <= n && delta * delta < *r2 {
                self.locate(far, x, heap, r2);
            }
        }
        let d2 = (p.position() - x).length_squared();
        if d2 < *r2 {
            heap.push(d2, p);
            if heap.full() {
                *r2 = heap.top();
            }
        }
    }

    /// Calls `f(photon, squared distance)` for every photon within distance √`r2` of `x`.
    pub fn within<F: FnMut(&Photon, f32)>(&self, x: Vec3, r2: f32, mut f: F) {
        if !self.is_empty() {
            self.range(1, x, r2, &mut f);
        }
    }

    fn range<F: FnMut(&Photon, f32)>(&self, i: usize, x: Vec3, r2: f32, f: &mut F) {
        let n = self.nodes.len();
        let p = &self.nodes[i - 1];
        let axis = p.axis as usize;
        let left = 2 * i;
        if left <= n && axis < 3 {
            let delta = x[axis] - p.position[axis];
            // Left subtree: coordinates ≤ the plane; right: ≥.
            if delta < 0.0 || delta * delta < r2 {
                self.range(left, x, r2, f);
            }
            if left < n && (delta >= 0.0 || delta * delta < r2) {
                self.range(left + 1, x, r2, f);
            }
        }
        let d2 = (p.position() - x).length_squared();
        if d2 < r2 {
            f(p, d2);
        }
    }
}

/// A bounded max-heap of (squared distance, photon) on the caller's vector.
struct MaxHeap<'v, 'a> {
    items: &'v mut Vec<(f32, &'a Photon)>,
    k: usize,
}

impl<'a> MaxHeap<'_, 'a> {
    fn full(&self) -> bool {
        self.items.len() == self.k
    }
    fn top(&self) -> f32 {
        self.items[0].0
    }
    /// Inserts; when full, replaces the farthest (the caller only pushes what is nearer than it).
    fn push(&mut self, d2: f32, p: &'a Photon) {
        let v = &mut *self.items;
        if v.len() < self.k {
            v.push((d2, p));
            let mut i = v.len() - 1;
            while i > 0 {
                let parent = (i - 1) / 2;
                if v[parent].0 >= v[i].0 {
                    break;
                }
                v.swap(parent, i);
                i = parent;
            }
        } else {
            v[0] = (d2, p);
            let mut i = 0;
            loop {
                let (l, r) = (2 * i + 1, 2 * i + 2);
                let mut m = i;
                if l < v.len() && v[l].0 > v[m].0 {
                    m = l;
                }
                if r < v.len() && v[r].0 > v[m].0 {
                    m = r;
                }
                if m == i {
                    break;
                }
                v.swap(m, i);
                i = m;
            }
        }
    }
}

/// Partitions `seg` in place into its left-balanced median layout: the subtree's root at position
/// `left_subtree_size(len)`, smaller coordinates (along its axis) before it, larger after, and so on
/// recursively. The root's axis is written into its `axis` byte.
fn partition(seg: &mut [Photon]) {
    let n = seg.len();
    if n == 0 {
        return;
    }
    if n == 1 {
        seg[0].axis = Photon::NO_AXIS;
        return;
    }
    let (lo, hi) = seg.iter().fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| {
        (lo.min(p.position()), hi.max(p.position()))
    });
    let e = hi - lo;
    let axis = if e.x >= e.y && e.x >= e.z { 0 } else if e.y >= e.z { 1 } else { 2 };
    let m = left_subtree_size(n);
    seg.select_nth_unstable_by(m, |a, b| a.position[axis].total_cmp(&b.position[axis]));
    seg[m].axis = axis as u8;
    let (left, rest) = seg.split_at_mut(m);
    let right = &mut rest[1..];
    if n > PARALLEL_BUILD {
        rayon::join(|| partition(left), || partition(right));
    } else {
        partition(left);
        partition(right);
    }
}

/// The heap index (1-based) of the photon at position `p` of a partitioned array of `n` photons:
/// the descent from the root, each subtree's root sitting at its left-subtree size.
fn heap_index(mut p: usize, mut n: usize) -> usize {
    let mut i = 1;
    loop {
        let m = left_subtree_size(n);
        if p == m {
            return i;
        }
        if p < m {
            n = m;
            i *= 2;
        } else {
            p -= m + 1;
            n -= m + 1;
            i = 2 * i + 1;
        }
    }
}

/// Permutes the partitioned photons into heap order in place, following the permutation's cycles;
/// a photon moved to its place is marked in its `axis` byte until all are.
fn to_heap_order(photons: &mut [Photon]) {
    let n = photons.len();
    for start in 0..n {
        if photons[start].axis & PLACED != 0 {
            continue;
        }
        let mut carried = photons[start];
        let mut pos = start;
        loop {
            let dest = heap_index(pos, n) - 1;
            carried.axis |= PLACED;
            std::mem::swap(&mut carried, &mut photons[dest]);
            // `carried` now holds the photon that was at `dest`; it goes where `dest` maps to.
            pos = dest;
            if dest == start {
                break;
            }
        }
    }
    for p in photons.iter_mut() {
        p.axis &= !PLACED;
    }
}

/// Asks the processor to bring the cache line at `p` in (a hint; nothing is read).
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is only a hint: it reads nothing architecturally and cannot fault, and
    // `p` points into (or one past the end of) a live slice.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// The items in bucket order (item `i` in bucket `cells[i]`, bucket b from `starts[b]`), each
/// bucket's items in item order. One task per run of buckets copies their items into its own part
/// of the array, so the copies run in parallel and the layout is the same for any thread count.
fn copy_by_bucket<T: Located>(items: &[T], cells: &[u32], starts: &[u32]) -> Vec<T> {
    let buckets = starts.len() - 1;
    let tasks = rayon::current_num_threads().clamp(1, 16);
    // Task k copies buckets runs[k] .. runs[k + 1], about an equal share of the items.
    let runs: Vec<usize> = (0..=tasks).map(|k| if k == tasks { buckets } else { starts.partition_point(|&s| (s as usize) < k * items.len() / tasks) }).collect();
    let mut out = vec![T::default(); items.len()];
    let mut parts = Vec::with_capacity(tasks);
    let mut rest = &mut out[..];
    for k in 0..tasks {
        let (part, tail) = rest.split_at_mut((starts[runs[k + 1]] - starts[runs[k]]) as usize);
        parts.push((runs[k]..runs[k + 1], part));
        rest = tail;
    }
    parts.into_par_iter().for_each(|(run, part)| {
        let mut fill: Vec<u32> = starts[run.clone()].iter().map(|&s| s - starts[run.start]).collect();
        for (p, &c) in items.iter().zip(cells) {
            if run.contains(&(c as usize)) {
                let f = &mut fill[c as usize - run.start];
                part[*f as usize] = *p;
                *f += 1;
            }
        }
    });
    out
}

/// Anything with a position that a [`HashGrid`] can hold: photons here, chapter 9's light vertices.
pub trait Located: Copy + Default + Send + Sync {
    fn location(&self) -> Vec3;
}

impl Located for Photon {
    #[inline]
    fn location(&self) -> Vec3 {
        self.position()
    }
}

/// A spatial hash grid for fixed-radius queries (Teschner et al. 2003; SmallVCM's `HashGrid`):
/// cells of side 2r (or more, `with_cells`), hashed into a table as long as the item count; each
/// cell's items stored contiguously (a counting sort), so a query reads them in order. A query
/// within r of x needs at most the 2 × 2 × 2 cells around x. Generic over what it stores
/// (photons by default).
#[derive(Clone, Debug, Default)]
pub struct HashGrid<T = Photon> {
    photons: Vec<T>,
    /// `starts[h] .. starts[h + 1]`: the items of hash bucket h.
    starts: Vec<u32>,
    origin: Vec3,
    /// 1 / the cells' side on each axis.
    inv_cell: Vec3,
    radius2: f32,
}

impl<T: Located> HashGrid<T> {
    /// A grid for queries of radius `radius`, with cells of side 2r.
    #[must_use]
    pub fn build(photons: &[T], radius: f32) -> Self {
        Self::with_cells(photons, radius, 2.0 * radius)
    }

    /// A grid for queries of radius `radius` with cells of side `cell` (at least 2r). A query
    /// box of side 2r reaches two cells per axis when the cells' side is 2r, so a query reads 8
    /// buckets; with cells of side 4r it stays inside one cell per axis half the time and reads
    /// 1.5³ ≈ 3.4 buckets on average, for about twice the candidates on a surface. Where every
    /// query has the full radius (BPM, VCM), the fewer scattered reads win; where most balls are
    /// smaller (PPM's shrinking radii), the smaller cells do.
    #[must_use]
    pub fn with_cells(photons: &[T], radius: f32, cell: f32) -> Self {
        debug_assert!(cell >= 2.0 * radius, "a query must not reach beyond the neighbouring cells");
        let buckets = photons.len().max(1);
        // The cells laid over the items' bounds so that both ends of every axis fall in the middle
        // of a cell: on each axis a whole number of cells (at least `cell` wide) spans the bounds,
        // and the grid starts half a cell before them. Items on a wall at either end of the box
        // (the floor, the ceiling) then lie half a cell from a cell's faces, and a query there
        // reads one layer of cells across the wall instead of two, the outer one empty.
        let (lo, hi) = photons.par_iter().map(|p| (p.location(), p.location())).reduce(|| (Vec3::INFINITY, Vec3::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)));
        let extent = (hi - lo).max(Vec3::ZERO);
        let per_axis = (extent / cell).floor().max(Vec3::ONE);
        let size = (extent / per_axis).max(Vec3::splat(cell));
        let origin = if photons.is_empty() { Vec3::ZERO } else { lo - 0.5 * size };
        let mut g = HashGrid { photons: Vec::new(), starts: vec![0; buckets + 1], origin, inv_cell: size.recip(), radius2: radius * radius };
        // A counting sort by bucket: the items' buckets (in parallel), their counts, the buckets'
        // starts, then the items copied into place (`copy_by_bucket`).
        let cells: Vec<u32> = photons.par_iter().map(|p| g.bucket(g.cell(p.location()))).collect();
        for &c in &cells {
            g.starts[c as usize + 1] += 1;
        }
        for i in 0..buckets {
            g.starts[i + 1] += g.starts[i];
        }
        g.photons = copy_by_bucket(photons, &cells, &g.starts);
        g
    }

    fn cell(&self, x: Vec3) -> [i32; 3] {
        let c = ((x - self.origin) * self.inv_cell).floor();
        [c.x as i32, c.y as i32, c.z as i32]
    }

    /// The bucket of cell `c`: its Morton code (the bits of x, y and z interleaved) modulo the
    /// table size. Unlike the usual multiplicative hash (Teschner et al. 2003, SmallVCM), it keeps
    /// neighbouring cells in neighbouring buckets, so the eight cells of a query, and the queries
    /// of neighbouring pixels, mostly fall on memory already in the cache; cells far apart still
    /// spread over the whole table.
    fn bucket(&self, c: [i32; 3]) -> u32 {
        // Spreads the low 21 bits of v to every third bit.
        fn spread(v: i32) -> u64 {
            let mut x = u64::from(v as u32) & 0x1f_ffff;
            x = (x | x << 32) & 0x1f_0000_0000_ffff;
            x = (x | x << 16) & 0x1f_0000_ff00_00ff;
            x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
            x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
            x = (x | x << 2) & 0x1249_2492_4924_9249;
            x
        }
        let morton = spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2;
        (morton % (self.starts.len() as u64 - 1)) as u32
    }

    /// Calls `f(item, squared distance)` for every item within the grid's radius of `x`.
    pub fn within<F: FnMut(&T, f32)>(&self, x: Vec3, f: F) {
        self.within_radius(x, self.radius2, f);
    }

    /// Calls `f(item, squared distance)` for every item within distance √`r2` of `x`, for any
    /// `r2` up to the grid's radius² (progressive photon mapping's shrinking radii). Only the
    /// cells the ball's box reaches are read: on each axis x's cell, and the neighbour across a
    /// face the box crosses — 2 × 2 × 2 cells at the grid's radius, one for a ball well inside its
    /// cell.
    pub fn within_radius<F: FnMut(&T, f32)>(&self, x: Vec3, r2: f32, mut f: F) {
        if self.photons.is_empty() {
            return;
        }
        let r2 = r2.min(self.radius2);
        // The cells the ball's box overlaps, per axis, found with the rounding that placed the
        // items (it keeps their order), the radius padded by a few ulps of the coordinates: every
        // item within the ball lies in one of them. x's own cell first, then the neighbour below
        // and the one above if the box reaches them (one side only for a ball of at most half a
        // cell, barring rounding).
        let pad = r2.sqrt() * (1.0 + 1e-5) + (x - self.origin).abs().max_element() * 1e-6;
        let (lo, c, hi) = (self.cell(x - Vec3::splat(pad)), self.cell(x), self.cell(x + Vec3::splat(pad)));
        let span = |a: usize| {
            let mut cells = [c[a]; 3];
            let mut n = 1;
            if lo[a] < c[a] {
                cells[n] = c[a] - 1;
                n += 1;
            }
            if hi[a] > c[a] {
                cells[n] = c[a] + 1;
                n += 1;
            }
            (cells, n)
        };
        let ((xs, nx), (ys, ny), (zs, nz)) = (span(0), span(1), span(2));
        // First the buckets, each once (two cells can share one), then their bounds, then every
        // cache line of their items prefetched: the loads do not wait on one another, so the
        // processor overlaps their cache misses instead of taking them one after the other.
        let mut buckets = [0u32; 27];
        let mut n = 0;
        for &cz in &zs[..nz] {
            for &cy in &ys[..ny] {
                for &cx in &xs[..nx] {
                    let b = self.bucket([cx, cy, cz]);
                    if !buckets[..n].contains(&b) {
                        buckets[n] = b;
                        n += 1;
                    }
                }
            }
        }
        let mut ranges = [(0usize, 0usize); 27];
        for (range, &b) in ranges.iter_mut().zip(&buckets[..n]) {
            *range = (self.starts[b as usize] as usize, self.starts[b as usize + 1] as usize);
            let items = &self.photons[range.0..range.1];
            let base = items.as_ptr().cast::<u8>();
            for offset in (0..std::mem::size_of_val(items)).step_by(64) {
                prefetch(base.wrapping_add(offset));
            }
        }
        for &(start, end) in &ranges[..n] {
            for p in &self.photons[start..end] {
                let d2 = (p.location() - x).length_squared();
                if d2 < r2 {
                    f(p, d2);
                }
            }
        }
    }

    /// Bytes of memory per item.
    #[must_use]
    pub fn bytes_per_photon(&self) -> f64 {
        (self.photons.capacity() * std::mem::size_of::<T>() + self.starts.capacity() * 4) as f64 / self.photons.len().max(1) as f64
    }
}
