//! A bounding volume hierarchy over any primitives: a binary tree built with the binned surface-area
//! heuristic (Wald 2007, "On fast construction of SAH-based bounding volume hierarchies"), then
//! collapsed into a 4-wide tree whose four child boxes are tested at once in SIMD (Dammertz et al.
//! 2008, "Shallow bounding volume hierarchies for fast SIMD ray tracing of incoherent rays"), and
//! traversed nearest child first with an explicit stack.

use crate::geometry::{gamma_slab, Aabb, Ray};
use glam::{BVec4A, Vec3A, Vec4};
use std::mem::MaybeUninit;

#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Node {
    min: Vec3A,
    max: Vec3A,
    /// Leaf: index of the first primitive. Interior: index of the second child (the first follows).
    offset: u32,
    count: u32,
}

/// A 4-wide node: the boxes of up to four children in structure-of-arrays form.
#[derive(Clone, Copy, Debug)]
struct Node4 {
    min: [Vec4; 3],
    max: [Vec4; 3],
    /// Per child: an interior node index, or `LEAF | first << 3 | count` for a leaf, or `EMPTY`.
    child: [u32; 4],
    /// Bit i set: child i is not `EMPTY`.
    live: u32,
}

const LEAF: u32 = 1 << 31;
/// Traversal stack entries. A 4-wide level adds at most 3, so a tree of depth ≤ 15 fits; the build
/// guarantees that (see `Bvh::build`).
const STACK: usize = 48;
const EMPTY: u32 = u32::MAX;

/// The hierarchy; `order[i]` is the caller's index of the i-th primitive in traversal order.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// The binary tree of the build (kept only until it is collapsed).
    nodes: Vec<Node>,
    wide: Vec<Node4>,
    /// Build with median splits and collapse level by level (the fallback that bounds the depth).
    balanced: bool,
    pub order: Vec<u32>,
    /// The caller should test every primitive instead of traversing (scenes of at most
    /// [`BRUTE_FORCE_MAX`] primitives, where the tree costs more than it saves). The traversals
    /// leave that loop to the caller, so each calls its leaf test from one place only, where it
    /// is inlined.
    pub brute_force: bool,
}

/// Scenes with this many primitives or fewer are intersected without traversal.
pub const BRUTE_FORCE_MAX: usize = 24;

const BINS: usize = 16;
/// Leaves the SAH may keep whole when splitting does not pay (the 4-wide encoding holds up to 7).
const MAX_LEAF_SAH: usize = 7;
const MAX_LEAF: usize = 2;

struct BuildPrim {
    bounds: Aabb,
    centre: Vec3A,
    index: u32,
}

impl Bvh {
    /// Builds over the given primitive bounds.
    #[must_use]
    pub fn build(bounds: &[Aabb]) -> Self {
        Self::build_with(bounds, false)
    }

    fn build_with(bounds: &[Aabb], balanced: bool) -> Self {
        let mut prims: Vec<BuildPrim> =
            bounds.iter().enumerate().map(|(i, b)| BuildPrim { bounds: *b, centre: b.centre(), index: i as u32 }).collect();
        let mut bvh = Bvh { nodes: Vec::with_capacity(2 * bounds.len().max(1)), wide: Vec::new(), balanced, order: Vec::with_capacity(bounds.len()), brute_force: bounds.len() <= BRUTE_FORCE_MAX };
        if !prims.is_empty() {
            bvh.build_rec(&mut prims);
            let (_, depth) = bvh.collapse(0);
            if 3 * depth + 1 > STACK {
                // A tree too deep for the traversal stack (a pathological distribution of
                // primitives): rebuild balanced. Median splits give depth ⌈log₂(n/2)⌉ ≤ 30 for
                // any n < 2³¹, and collapsing two levels a node halves it: 3 · 15 + 1 ≤ STACK.
                bvh.nodes.clear();
                bvh.wide.clear();
                bvh.order.clear();
                bvh.balanced = true;
                bvh.build_rec(&mut prims);
                let (_, depth) = bvh.collapse(0);
                assert!(3 * depth < STACK, "BVH depth {depth} exceeds the traversal stack");
            }
        }
        bvh.nodes = Vec::new();
        bvh
    }

    fn build_rec(&mut self, prims: &mut [BuildPrim]) -> usize {
        let node_index = self.nodes.len();
        let bounds = prims.iter().fold(Aabb::EMPTY, |a, p| a.union(p.bounds));
        self.nodes.push(Node { min: bounds.min, max: bounds.max, offset: 0, count: 0 });
        let make_leaf = |bvh: &mut Bvh, prims: &mut [BuildPrim]| {
            bvh.nodes[node_index].offset = bvh.order.len() as u32;
            bvh.nodes[node_index].count = prims.len() as u32;
            bvh.order.extend(prims.iter().map(|p| p.index));
        };
        if prims.len() <= MAX_LEAF {
            make_leaf(self, prims);
            return node_index;
        }
        let cb = prims.iter().fold(Aabb::EMPTY, |a, p| a.grow(p.centre));
        let ext = cb.extent();
        let axis = if ext.x >= ext.y && ext.x >= ext.z { 0 } else if ext.y >= ext.z { 1 } else { 2 };
        let mid = if ext[axis] <= 0.0 {
            // All centroids coincide: split in the middle of the list.
            prims.len() / 2
        } else if self.balanced {
            // The fallback build: median splits, a balanced tree.
            let m = prims.len() / 2;
            prims.select_nth_unstable_by(m, |a, b| a.centre[axis].total_cmp(&b.centre[axis]));
            m
        } else {
            let scale = BINS as f32 / ext[axis];
            let bin_of = |c: Vec3A| (((c[axis] - cb.min[axis]) * scale) as usize).min(BINS - 1);
            let mut bin_bounds = [Aabb::EMPTY; BINS];
            let mut bin_count = [0usize; BINS];
            for p in prims.iter() {
                let b = bin_of(p.centre);
                bin_bounds[b] = bin_bounds[b].union(p.bounds);
                bin_count[b] += 1;
            }
            // Sweep from the right, then from the left, to get the SAH cost of each split plane.
            let mut right_area = [0.0f32; BINS];
            let mut acc = Aabb::EMPTY;
            let mut cnt = 0;
            let mut right_cnt = [0usize; BINS];
            for i in (1..BINS).rev() {
                acc = acc.union(bin_bounds[i]);
                cnt += bin_count[i];
                right_area[i] = if acc.is_empty() { 0.0 } else { acc.surface_area() };
                right_cnt[i] = cnt;
            }
            let mut best = (f32::INFINITY, 0usize);
            let mut acc = Aabb::EMPTY;
            let mut cnt = 0;
            for i in 0..BINS - 1 {
                acc = acc.union(bin_bounds[i]);
                cnt += bin_count[i];
                if cnt == 0 || right_cnt[i + 1] == 0 {
                    continue;
                }
                let cost = acc.surface_area() * cnt as f32 + right_area[i + 1] * right_cnt[i + 1] as f32;
                if cost < best.0 {
                    best = (cost, i);
                }
            }
            let leaf_cost = bounds.surface_area() * prims.len() as f32;
            if best.0 >= leaf_cost && prims.len() <= MAX_LEAF_SAH {
                make_leaf(self, prims);
                return node_index;
            }
            let split = best.1;
            let mut l = 0;
            for i in 0..prims.len() {
                if bin_of(prims[i].centre) <= split {
                    prims.swap(i, l);
                    l += 1;
                }
            }
            if l == 0 || l == prims.len() { prims.len() / 2 } else { l }
        };
        let (left, right) = prims.split_at_mut(mid);
        self.build_rec(left);
        let second = self.build_rec(right);
        self.nodes[node_index].offset = second as u32;
        node_index
    }

}

impl Bvh {
    /// The child encoding of binary node `n`, and the depth of the 4-wide subtree below it.
    fn encode(&mut self, n: usize) -> (u32, usize) {
        let node = self.nodes[n];
        if node.count > 0 {
            assert!(node.count < 8 && node.offset < (1 << 28), "leaf too large for the 4-wide encoding");
            (LEAF | node.offset << 3 | node.count, 0)
        } else {
            let (i, d) = self.collapse(n);
            (i as u32, d)
        }
    }

    /// Collapses the binary subtree at `n` into 4-wide nodes; returns the index of its root and the
    /// subtree's depth.
    fn collapse(&mut self, n: usize) -> (usize, usize) {
        // Open the interior child with the largest surface area until there are four children.
        let mut kids: Vec<usize> = if self.nodes[n].count > 0 { vec![n] } else { vec![n + 1, self.nodes[n].offset as usize] };
        if self.balanced {
            // Two binary levels a node: open both children.
            kids = kids.iter().flat_map(|&k| if self.nodes[k].count > 0 { vec![k] } else { vec![k + 1, self.nodes[k].offset as usize] }).collect();
        }
        while !self.balanced && kids.len() < 4 {
            let area = |bvh: &Bvh, k: usize| {
                let nd = &bvh.nodes[k];
                Aabb { min: nd.min, max: nd.max }.surface_area()
            };
            let Some((pos, _)) = kids
                .iter()
                .enumerate()
                .filter(|(_, &k)| self.nodes[k].count == 0)
                .max_by(|a, b| area(self, *a.1).total_cmp(&area(self, *b.1)))
            else {
                break;
            };
            let k = kids.remove(pos);
            kids.insert(pos, self.nodes[k].offset as usize);
            kids.insert(pos, k + 1);
        }
        let index = self.wide.len();
        self.wide.push(Node4 { min: [Vec4::splat(f32::INFINITY); 3], max: [Vec4::splat(f32::NEG_INFINITY); 3], child: [EMPTY; 4], live: 0 });
        let mut depth = 1;
        for (lane, &k) in kids.iter().enumerate() {
            let nd = self.nodes[k];
            let (code, d) = self.encode(k);
            depth = depth.max(d + 1);
            let w = &mut self.wide[index];
            for axis in 0..3 {
                w.min[axis][lane] = nd.min[axis];
                w.max[axis][lane] = nd.max[axis];
            }
            w.child[lane] = code;
            w.live |= 1 << lane;
        }
        (index, depth)
    }

    /// Which of a node's four boxes the ray enters before `t_max`, and where.
    #[inline(always)]
    fn enter(node: &Node4, o: &[Vec4; 3], inv: &[Vec4; 3], t_max: f32) -> (BVec4A, Vec4) {
        let mut t_in = Vec4::ZERO;
        let mut t_out = Vec4::splat(t_max);
        for axis in 0..3 {
            let t0 = (node.min[axis] - o[axis]) * inv[axis];
            let t1 = (node.max[axis] - o[axis]) * inv[axis];
            t_in = t_in.max(t0.min(t1));
            // pbrt-v3 §3.9.2: widen the far distance by 1 + 2γ₃ so rounding never culls a box.
            t_out = t_out.min(t0.max(t1) * Vec4::splat(gamma_slab()));
        }
        (t_in.cmple(t_out), t_in)
    }

    #[inline(always)]
    fn ray_lanes(ray: &Ray) -> ([Vec4; 3], [Vec4; 3]) {
        // A zero direction component would make 0 · ∞ = NaN for a box face through the origin (a ray
        // in the plane of a face, as rays along a closed mesh's edges are) and lose the box. The
        // largest finite float instead gives 0 there and ±∞ elsewhere, which is the right interval.
        let inv = ray.d.recip();
        let inv = Vec3A::select(inv.is_finite_mask(), inv, Vec3A::splat(f32::MAX).copysign(ray.d));
        (
            [Vec4::splat(ray.o.x), Vec4::splat(ray.o.y), Vec4::splat(ray.o.z)],
            [Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z)],
        )
    }

    /// Closest hit: `leaf(i, t_max)` tests primitive `order[i]` and returns its distance if it is hit
    /// closer than `t_max`. Returns the nearest (t, i). Children are visited nearest entry first, and
    /// a postponed child is dropped once a hit closer than its entry is known.
    #[inline]
    pub fn closest<F: FnMut(usize, f32) -> Option<f32>>(&self, ray: &Ray, mut leaf: F) -> Option<(f32, usize)> {
        if self.wide.is_empty() {
            return None;
        }
        let (o, inv) = Self::ray_lanes(ray);
        let mut t_max = ray.t_max;
        let mut best = None;
        let mut stack = Stack::<(u32, f32)>::new();
        // The node being visited; postponed children wait on the stack with their entry distance.
        let mut code = 0;
        loop {
            if code & LEAF != 0 {
                let start = ((code & !LEAF) >> 3) as usize;
                for i in start..start + (code & 7) as usize {
                    if let Some(t) = leaf(i, t_max) {
                        t_max = t;
                        best = Some((t, i));
                    }
                }
            } else {
                let node = &self.wide[code as usize];
                let (hit, t_in) = Self::enter(node, &o, &inv, t_max);
                let bits = hit.bitmask() & node.live;
                if bits != 0 {
                    let t_in = t_in.to_array();
                    if bits & (bits - 1) == 0 {
                        // One child entered: visit it without going through the stack.
                        code = node.child[bits.trailing_zeros() as usize];
                        continue;
                    }
                    // Sort the children entered, farthest first; push all but the nearest, which is
                    // visited next (the order in which they are reached is that of a plain
                    // nearest-first stack).
                    let mut lanes = [0usize; 4];
                    let mut k = 0;
                    let mut rest = bits;
                    while rest != 0 {
                        let lane = rest.trailing_zeros() as usize;
                        rest &= rest - 1;
                        let mut j = k;
                        while j > 0 && t_in[lanes[j - 1]] < t_in[lane] {
                            lanes[j] = lanes[j - 1];
                            j -= 1;
                        }
                        lanes[j] = lane;
                        k += 1;
                    }
                    for &lane in &lanes[..k - 1] {
                        stack.push((node.child[lane], t_in[lane]));
                    }
                    code = node.child[lanes[k - 1]];
                    continue;
                }
            }
            // Next: the nearest postponed child that a hit found since has not ruled out.
            loop {
                let Some((c, t_enter)) = stack.pop() else { return best };
                if t_enter <= t_max {
                    code = c;
                    break;
                }
            }
        }
    }

    /// Any hit closer than `ray.t_max` (for shadow rays).
    #[inline]
    pub fn any<F: FnMut(usize, f32) -> bool>(&self, ray: &Ray, mut leaf: F) -> bool {
        if self.wide.is_empty() {
            return false;
        }
        let (o, inv) = Self::ray_lanes(ray);
        let mut stack = Stack::<u32>::new();
        stack.push(0);
        while let Some(code) = stack.pop() {
            if code & LEAF != 0 {
                let start = ((code & !LEAF) >> 3) as usize;
                if (start..start + (code & 7) as usize).any(|i| leaf(i, ray.t_max)) {
                    return true;
                }
                continue;
            }
            let node = &self.wide[code as usize];
            let bits = Self::enter(node, &o, &inv, ray.t_max).0.bitmask();
            for lane in 0..4 {
                if bits & (1 << lane) != 0 && node.child[lane] != EMPTY {
                    stack.push(node.child[lane]);
                }
            }
        }
        false
    }
}

/// The traversal stack: a fixed array that is not cleared for every ray (nothing reads an entry
/// that was not pushed, so clearing its [`STACK`] entries is wasted work). Only entries below
/// `len` are ever read.
struct Stack<T: Copy> {
    items: [MaybeUninit<T>; STACK],
    len: usize,
}

impl<T: Copy> Stack<T> {
    #[inline(always)]
    fn new() -> Self {
        Stack { items: [const { MaybeUninit::uninit() }; STACK], len: 0 }
    }

    #[inline(always)]
    fn push(&mut self, v: T) {
        // Indexing checks the bound: the build keeps trees shallow enough (see `Bvh::build`).
        self.items[self.len] = MaybeUninit::new(v);
        self.len += 1;
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every entry below `len` was written by `push` before `len` passed it.
        Some(unsafe { self.items[self.len].assume_init() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(bounds: &[Aabb], ray: &Ray) -> Option<usize> {
        // Hit = the ray passes through the box; the "distance" is the entry distance.
        let mut best: Option<(f32, usize)> = None;
        for (i, b) in bounds.iter().enumerate() {
            if let Some(t) = entry(b, ray) {
                if best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, i));
                }
            }
        }
        best.map(|b| b.1)
    }

    fn entry(b: &Aabb, ray: &Ray) -> Option<f32> {
        let inv = ray.d.recip();
        let t0 = (b.min - ray.o) * inv;
        let t1 = (b.max - ray.o) * inv;
        let enter = t0.min(t1).max_element().max(0.0);
        let exit = t0.max(t1).min_element();
        (enter <= exit).then_some(enter)
    }

    /// Trees of every shape give the brute-force answer: SAH and balanced (the fallback for trees too
    /// deep for the stack) builds, over random boxes and over a chain of exponentially spaced boxes
    /// (SAH splits peel a few at a time there, the deepest tree binned SAH makes).
    #[test]
    fn wide_traversal_matches_brute_force() {
        let mut rng = crate::rng::Rng::new(3, 4);
        let random: Vec<Aabb> = (0..500)
            .map(|_| {
                let c = Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * 10.0;
                let e = Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * 0.3 + Vec3A::splat(0.01);
                Aabb { min: c - e, max: c + e }
            })
            .collect();
        let chain: Vec<Aabb> = (0..120)
            .map(|i| {
                let x = 1.5f32.powi(i);
                Aabb { min: Vec3A::new(x, -0.5, -0.5), max: Vec3A::new(x * 1.01, 0.5, 0.5) }
            })
            .collect();
        for (name, bounds, balanced) in [("random", &random, false), ("random", &random, true), ("chain", &chain, false), ("chain", &chain, true)] {
            let bvh = Bvh::build_with(bounds, balanced);
            for k in 0..4000 {
                let o = if name == "chain" {
                    Vec3A::new(-1.0, rng.uniform() - 0.5, rng.uniform() - 0.5)
                } else {
                    Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * 12.0 - Vec3A::ONE
                };
                let d = if name == "chain" && k % 2 == 0 { Vec3A::X } else { crate::sampling::sample_uniform_sphere(rng.uniform2()) };
                let ray = Ray::new(o, d);
                let got = bvh.closest(&ray, |i, t_max| entry(&bounds[bvh.order[i] as usize], &ray).filter(|&t| t < t_max)).map(|(_, i)| bvh.order[i] as usize);
                let want = brute(bounds, &ray);
                match (got, want) {
                    (Some(g), Some(w)) => assert_eq!(entry(&bounds[g], &ray), entry(&bounds[w], &ray), "{name}: ray {k}"),
                    (g, w) => assert_eq!(g, w, "{name}: ray {k}"),
                }
                let any = bvh.any(&ray, |i, _| entry(&bounds[bvh.order[i] as usize], &ray).is_some());
                assert_eq!(any, want.is_some(), "{name}: any, ray {k}");
            }
        }
    }
}
