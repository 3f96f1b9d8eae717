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
//! - [`KdTree::nearest_where`]: the nearest photon that passes a test (chapter 7's precomputed
//!   radiance: the nearest record with a similar normal).
//!
//! Each search tries a node before its subtrees (Jensen's `locate_photons` tries it after them): the
//! node lies on its splitting plane, so when it is a candidate it can shrink the radius before the
//! far side is decided on. The same photons are found either way.
//!
//! For comparison, the engine's hash grid (`src/hashgrid.rs`, the structure SmallVCM merges with)
//! sorts photons into cells of a fixed size: it answers a fixed-radius query by reading the few
//! cells around the point and nothing else, but cannot answer "the k nearest". Chapters 8–10 use it
//! where every query has a fixed radius; `cargo bench --bench kdtree` measures both.
//!
//! The book's page: `book/src/ch05-kd-tree.md`. Tests: `tests/ch05_kdtree.rs`.

use crate::chapters::photons::Photon;
use glam::{Vec3, Vec3A};

/// A photon's position as glam's scalar `Vec3`. The searches and the build work in `Vec3`, not the
/// engine's SIMD `Vec3A`: a photon stores its position as three packed floats (the 20-byte record),
/// which a `Vec3A` would gather into one 16-byte register at every node visited, while a split
/// needs just one coordinate. With `Vec3A` here the k-NN search ran 1.3–1.4× slower
/// (`cargo bench --bench kdtree`, 2026-12-24); the distances are the same bits either way.
#[inline]
fn at(p: &Photon) -> Vec3 {
    Vec3::from_array(p.position)
}

/// A left-balanced kd-tree over photons, in heap order: node i (1-based) is `nodes[i − 1]`.
#[derive(Clone, Debug, Default)]
pub struct KdTree {
    nodes: Vec<Photon>,
}

/// Marks a photon as moved to its heap position during the in-place permutation.
const PLACED: u8 = 0x80;

/// Photons in a subtree below which the build no longer splits into parallel tasks.
const PARALLEL_BUILD: usize = 20_000;

/// The number of nodes in the left subtree of a left-balanced tree of `n` nodes: where the median
/// goes, so that the tree fills every level but the last, and the last from the left, and can be
/// stored as a heap. Exercise ch05-left-subtree.
#[must_use]
pub fn left_subtree_size(n: usize) -> usize {
    if crate::exercises::on(crate::exercises::id::CH05_LEFT_SUBTREE) {
        return crate::exercises::ch05_left_subtree::left_subtree_size(n);
    }
    // solution ch05-left-subtree
    if n <= 1 {
        return 0;
    }
    let h = usize::BITS - 1 - n.leading_zeros(); // levels below the root
    let half = 1usize << (h - 1); // nodes of the last level under the left child, when full
    let last = n - ((1usize << h) - 1); // nodes on the last level
    (half - 1) + last.min(half)
    // end of solution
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
    pub fn nearest<'a>(&'a self, x: Vec3A, k: usize, max_r2: f32, out: &mut Vec<(f32, &'a Photon)>) -> f32 {
        out.clear();
        if k == 0 || self.is_empty() {
            return max_r2;
        }
        let mut heap = MaxHeap { items: out, k };
        let mut r2 = max_r2;
        self.locate(1, x.into(), &mut r2, &mut |p, d2, r2| {
            heap.push(d2, p);
            if heap.full() {
                *r2 = heap.top();
            }
        });
        r2
    }

    /// The photon nearest to `x` within distance √`max_r2` among those `accept` takes, with its
    /// squared distance: the search of [`KdTree::nearest`] with k = 1, where a photon is a candidate
    /// only if accepted (chapter 7's precomputed radiance wants the nearest with a similar normal).
    pub fn nearest_where(&self, x: Vec3A, max_r2: f32, accept: impl Fn(&Photon) -> bool) -> Option<(f32, &Photon)> {
        let mut best = None;
        let mut r2 = max_r2;
        if !self.is_empty() {
            self.locate(1, x.into(), &mut r2, &mut |p, d2, r2| {
                if accept(p) {
                    *r2 = d2;
                    best = Some(p);
                }
            });
        }
        best.map(|p| (r2, p))
    }

    /// The search of both (Jensen 2001, §6.3.2, `locate_photons`) from node `i`: every photon nearer
    /// to x than √`r2` is handed to `visit(photon, d², r2)`, which may shrink the radius.
    fn locate<'a, F: FnMut(&'a Photon, f32, &mut f32)>(&'a self, i: usize, x: Vec3, r2: &mut f32, visit: &mut F) {
        let n = self.nodes.len();
        let p = &self.nodes[i - 1];
        // The node itself first (Jensen tries it last): it lies on its splitting plane, so when it
        // is a candidate it may shrink the radius before the far side is decided on.
        let d2 = (at(p) - x).length_squared();
        if d2 < *r2 {
            visit(p, d2, r2);
        }
        let axis = p.axis as usize;
        let left = 2 * i;
        if left <= n && axis < 3 {
            // The side of the splitting plane x lies on first, then the other side if the plane is
            // nearer than the current search radius.
            let delta = x[axis] - p.position[axis];
            let (near, far) = if delta < 0.0 { (left, left + 1) } else { (left + 1, left) };
            if near <= n {
                self.locate(near, x, r2, visit);
            }
            if far <= n && delta * delta < *r2 {
                self.locate(far, x, r2, visit);
            }
        }
    }

    /// Calls `f(photon, squared distance)` for every photon within distance √`r2` of `x`.
    pub fn within<F: FnMut(&Photon, f32)>(&self, x: Vec3A, r2: f32, mut f: F) {
        if !self.is_empty() {
            self.range(1, x.into(), r2, &mut f);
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
        let d2 = (at(p) - x).length_squared();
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
        heap_push(self.items, self.k, d2, p);
    }
}

/// Inserts (`d2`, `item`) into the bounded max-heap `heap` of at most `k` items, the farthest
/// (largest d²) at `heap[0]`: while it holds fewer than k, add it and sift it up; once full (the
/// caller pushes only what is nearer than `heap[0]`), put it at the top in place of the farthest
/// and sift it down. The k-nearest search of Jensen (2001, §6.3.2) keeps its candidates so.
/// Exercise ch05-heap-push.
#[inline]
pub fn heap_push<T: Copy>(heap: &mut Vec<(f32, T)>, k: usize, d2: f32, item: T) {
    if crate::exercises::on(crate::exercises::id::CH05_HEAP_PUSH) {
        return crate::exercises::ch05_heap_push::heap_push(heap, k, d2, item);
    }
    // solution ch05-heap-push
    {
        let (v, p) = (heap, item);
        if v.len() < k {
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
    // end of solution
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
    let (lo, hi) = seg.iter().fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| (lo.min(at(p)), hi.max(at(p))));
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
