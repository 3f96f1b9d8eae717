//! A spatial hash grid for fixed-radius queries (Teschner et al. 2003; SmallVCM's `HashGrid`), the
//! engine's counterpart of the BVH for points: progressive photon mapping (chapter 8) and vertex
//! merging (chapters 9–10) search their photons or light vertices with it. Chapter 5 teaches the
//! kd-tree, which answers k-nearest queries too; this grid answers only "everything within r", and
//! does it faster: it reads the few cells around the point, in consecutive memory.
//!
//! What makes it fast lives here, not in a chapter: the counting sort into bucket order done in
//! parallel ([`copy_by_bucket`]), cells laid so that walls at the box's ends fall mid-cell, a
//! Morton-code hash that keeps neighbouring cells in neighbouring buckets, and a prefetch of every
//! cache line a query will read before it reads any.

use glam::Vec3A;
use rayon::prelude::*;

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

/// Anything with a position that a [`HashGrid`] can hold: chapter 4's photons, chapter 9's light
/// vertices.
pub trait Located: Copy + Default + Send + Sync {
    fn location(&self) -> Vec3A;
}

/// A spatial hash grid for fixed-radius queries (Teschner et al. 2003; SmallVCM's `HashGrid`):
/// cells of side 2r (or more, `with_cells`), hashed into a table as long as the item count; each
/// cell's items stored contiguously (a counting sort), so a query reads them in order. A query
/// within r of x needs at most the 2 × 2 × 2 cells around x. Generic over what it stores.
#[derive(Clone, Debug, Default)]
pub struct HashGrid<T> {
    items: Vec<T>,
    /// `starts[h] .. starts[h + 1]`: the items of hash bucket h.
    starts: Vec<u32>,
    origin: Vec3A,
    /// 1 / the cells' side on each axis.
    inv_cell: Vec3A,
    radius2: f32,
}

impl<T: Located> HashGrid<T> {
    /// A grid for queries of radius `radius`, with cells of side 2r.
    #[must_use]
    pub fn build(items: &[T], radius: f32) -> Self {
        Self::with_cells(items, radius, 2.0 * radius)
    }

    /// A grid for queries of radius `radius` with cells of side `cell` (at least 2r). A query
    /// box of side 2r reaches two cells per axis when the cells' side is 2r, so a query reads 8
    /// buckets; with cells of side 4r it stays inside one cell per axis half the time and reads
    /// 1.5³ ≈ 3.4 buckets on average, for about twice the candidates on a surface. Where every
    /// query has the full radius (BPM, VCM), the fewer scattered reads win; where most balls are
    /// smaller (PPM's shrinking radii), the smaller cells do.
    #[must_use]
    pub fn with_cells(items: &[T], radius: f32, cell: f32) -> Self {
        debug_assert!(cell >= 2.0 * radius, "a query must not reach beyond the neighbouring cells");
        let buckets = items.len().max(1);
        // The cells laid over the items' bounds so that both ends of every axis fall in the middle
        // of a cell: on each axis a whole number of cells (at least `cell` wide) spans the bounds,
        // and the grid starts half a cell before them. Items on a wall at either end of the box
        // (the floor, the ceiling) then lie half a cell from a cell's faces, and a query there
        // reads one layer of cells across the wall instead of two, the outer one empty.
        let (lo, hi) = items.par_iter().map(|p| (p.location(), p.location())).reduce(|| (Vec3A::INFINITY, Vec3A::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)));
        let extent = (hi - lo).max(Vec3A::ZERO);
        let per_axis = (extent / cell).floor().max(Vec3A::ONE);
        let size = (extent / per_axis).max(Vec3A::splat(cell));
        let origin = if items.is_empty() { Vec3A::ZERO } else { lo - 0.5 * size };
        let mut g = HashGrid { items: Vec::new(), starts: vec![0; buckets + 1], origin, inv_cell: size.recip(), radius2: radius * radius };
        // A counting sort by bucket: the items' buckets (in parallel), their counts, the buckets'
        // starts, then the items copied into place (`copy_by_bucket`).
        let cells: Vec<u32> = items.par_iter().map(|p| g.bucket(g.cell(p.location()))).collect();
        for &c in &cells {
            g.starts[c as usize + 1] += 1;
        }
        for i in 0..buckets {
            g.starts[i + 1] += g.starts[i];
        }
        g.items = copy_by_bucket(items, &cells, &g.starts);
        g
    }

    fn cell(&self, x: Vec3A) -> [i32; 3] {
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
    pub fn within<F: FnMut(&T, f32)>(&self, x: Vec3A, f: F) {
        self.within_radius(x, self.radius2, f);
    }

    /// Calls `f(item, squared distance)` for every item within distance √`r2` of `x`, for any
    /// `r2` up to the grid's radius² (progressive photon mapping's shrinking radii). Only the
    /// cells the ball's box reaches are read: on each axis x's cell, and the neighbour across a
    /// face the box crosses — 2 × 2 × 2 cells at the grid's radius, one for a ball well inside its
    /// cell.
    pub fn within_radius<F: FnMut(&T, f32)>(&self, x: Vec3A, r2: f32, mut f: F) {
        if self.items.is_empty() {
            return;
        }
        let r2 = r2.min(self.radius2);
        // The cells the ball's box overlaps, per axis, found with the rounding that placed the
        // items (it keeps their order), the radius padded by a few ulps of the coordinates: every
        // item within the ball lies in one of them. x's own cell first, then the neighbour below
        // and the one above if the box reaches them (one side only for a ball of at most half a
        // cell, barring rounding).
        let pad = r2.sqrt() * (1.0 + 1e-5) + (x - self.origin).abs().max_element() * 1e-6;
        let (lo, c, hi) = (self.cell(x - Vec3A::splat(pad)), self.cell(x), self.cell(x + Vec3A::splat(pad)));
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
            let items = &self.items[range.0..range.1];
            let base = items.as_ptr().cast::<u8>();
            for offset in (0..std::mem::size_of_val(items)).step_by(64) {
                prefetch(base.wrapping_add(offset));
            }
        }
        for &(start, end) in &ranges[..n] {
            for p in &self.items[start..end] {
                let d2 = (p.location() - x).length_squared();
                if d2 < r2 {
                    f(p, d2);
                }
            }
        }
    }

    /// Bytes of memory per item.
    #[must_use]
    pub fn bytes_per_item(&self) -> f64 {
        (self.items.capacity() * std::mem::size_of::<T>() + self.starts.capacity() * 4) as f64 / self.items.len().max(1) as f64
    }
}
