//! Rays and the two shapes: triangles (the watertight test of Woop, Benthin & Wald 2013, with
//! pbrt-v3's conservative bound on t) and spheres (the numerically careful quadratic of Haines et al.,
//! "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems, ch. 7).
//!
//! Robustness comes in three layers: (1) watertight edge tests, so a ray through a shared edge or vertex
//! hits one of the triangles; (2) hit points carry an absolute error bound and new rays start from an
//! origin offset just past it (`math::offset_ray_origin`), which is scale-invariant; (3) a ray remembers
//! the primitive it leaves, which a planar triangle can never hit again, and on which a sphere only
//! counts its far root when the ray goes inwards.
//!
//! Small scenes test their triangles eight at a time (`intersect_packet`: the same test, lane for
//! lane, in the SIMD vectors of the `wide` crate) instead of traversing a BVH.

use crate::math::gamma;
use glam::Vec3A;
/// One vector of packet lanes.
type Lanes = wide::f32x8;

/// No primitive.
pub const NO_PRIM: u32 = u32::MAX;

/// A ray `o + t d`, `t ∈ (0, t_max)`, with `d` normalised. `skip` names up to two primitives the ray
/// starts or ends on (see the module text).
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3A,
    pub d: Vec3A,
    pub t_max: f32,
    pub skip: [u32; 2],
}

impl Ray {
    #[must_use]
    pub fn new(o: Vec3A, d: Vec3A) -> Self {
        debug_assert!((d.length() - 1.0).abs() < 1e-3, "d must be normalised");
        Ray { o, d, t_max: f32::INFINITY, skip: [NO_PRIM; 2] }
    }
    #[must_use]
    pub fn skips(&self, prim: u32) -> bool {
        self.skip[0] == prim || self.skip[1] == prim
    }
}

/// Axis-aligned box.
#[derive(Clone, Copy, Debug)]
pub struct Aabb {
    pub min: Vec3A,
    pub max: Vec3A,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: Vec3A::splat(f32::INFINITY), max: Vec3A::splat(f32::NEG_INFINITY) };
    #[must_use]
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }
    #[must_use]
    pub fn grow(self, p: Vec3A) -> Aabb {
        Aabb { min: self.min.min(p), max: self.max.max(p) }
    }
    #[must_use]
    pub fn centre(&self) -> Vec3A {
        0.5 * (self.min + self.max)
    }
    #[must_use]
    pub fn extent(&self) -> Vec3A {
        (self.max - self.min).max(Vec3A::ZERO)
    }
    #[must_use]
    pub fn surface_area(&self) -> f32 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }
}

/// Per-ray constants of the watertight test: the dominant axis and the shear.
#[derive(Clone, Copy, Debug)]
pub struct RayShear {
    kx: usize,
    ky: usize,
    kz: usize,
    s: Vec3A,
}

impl RayShear {
    #[must_use]
    pub fn new(d: Vec3A) -> Self {
        let a = d.abs();
        let kz = if a.x > a.y { if a.x > a.z { 0 } else { 2 } } else if a.y > a.z { 1 } else { 2 };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let d = d.to_array();
        // One division: the shear's three coefficients share 1/d_z. Any shear keeps the test
        // watertight as long as every triangle the ray meets is transformed by the same one.
        let inv = 1.0 / d[kz];
        let s = Vec3A::new(d[kx] * inv, d[ky] * inv, inv);
        RayShear { kx, ky, kz, s }
    }
}

/// A triangle hit: distance and the barycentric weights of the three vertices.
#[derive(Clone, Copy, Debug)]
pub struct TriHit {
    pub t: f32,
    pub b: [f32; 3],
}

/// The watertight ray–triangle test (Woop, Benthin & Wald 2013), with the edge functions recomputed in
/// double precision when one is exactly zero, and pbrt-v3's conservative rejection of t ≤ δt (§3.9.6).
#[must_use]
#[inline(always)]
pub fn intersect_triangle(ray: &Ray, sh: &RayShear, p: &[Vec3A; 3], t_max: f32) -> Option<TriHit> {
    let (kx, ky, kz) = (sh.kx, sh.ky, sh.kz);
    // Plain arrays: indexing glam vectors by a run-time axis goes through a match.
    let a = (p[0] - ray.o).to_array();
    let b = (p[1] - ray.o).to_array();
    let c = (p[2] - ray.o).to_array();
    let ax = a[kx] - sh.s.x * a[kz];
    let ay = a[ky] - sh.s.y * a[kz];
    let bx = b[kx] - sh.s.x * b[kz];
    let by = b[ky] - sh.s.y * b[kz];
    let cx = c[kx] - sh.s.x * c[kz];
    let cy = c[ky] - sh.s.y * c[kz];
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 {
        let (ax, ay, bx, by, cx, cy) = (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
        u = (cx * by - cy * bx) as f32;
        v = (ax * cy - ay * cx) as f32;
        w = (bx * ay - by * ax) as f32;
    }
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let az = sh.s.z * a[kz];
    let bz = sh.s.z * b[kz];
    let cz = sh.s.z * c[kz];
    let tt = u * az + v * bz + w * cz;
    if det < 0.0 && (tt >= 0.0 || tt < t_max * det) {
        return None;
    }
    if det > 0.0 && (tt <= 0.0 || tt > t_max * det) {
        return None;
    }
    let inv = 1.0 / det;
    let t = tt * inv;
    if t <= delta_t([ax, bx, cx], [ay, by, cy], [az, bz, cz], [u, v, w], inv.abs()) {
        return None;
    }
    Some(TriHit { t, b: [u * inv, v * inv, w * inv] })
}

/// The numbers [`delta_t`] is computed in: `f32` for one triangle, packet lanes for eight.
trait Num: Copy + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self> {
    fn splat(x: f32) -> Self;
    /// max(|a|, |b|, |c|).
    fn abs_max3(a: Self, b: Self, c: Self) -> Self;
}

impl Num for f32 {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        x
    }
    #[inline(always)]
    fn abs_max3(a: Self, b: Self, c: Self) -> Self {
        a.abs().max(b.abs()).max(c.abs())
    }
}

impl Num for Lanes {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Lanes::splat(x)
    }
    /// `fast_max` is `f32::max` for the finite values of the lanes it is used on (those that pass
    /// the other tests).
    #[inline(always)]
    fn abs_max3(a: Self, b: Self, c: Self) -> Self {
        a.abs().fast_max(b.abs()).fast_max(c.abs())
    }
}

/// pbrt-v3 §3.9.6: the bound δt on the rounding error of a triangle hit's distance, which must be
/// exceeded for t to be conservatively greater than zero. From the sheared vertices' coordinates
/// (x, y and the scaled z of each), the edge functions `e` and 1 / |det|; one formula for the
/// scalar test and the packets, so both give the same bound to the bit.
#[inline(always)]
fn delta_t<T: Num>(x: [T; 3], y: [T; 3], z: [T; 3], e: [T; 3], inv_abs: T) -> T {
    let max_zt = T::abs_max3(z[0], z[1], z[2]);
    let delta_z = T::splat(gamma(3)) * max_zt;
    let max_xt = T::abs_max3(x[0], x[1], x[2]);
    let max_yt = T::abs_max3(y[0], y[1], y[2]);
    let delta_x = T::splat(gamma(5)) * (max_xt + max_zt);
    let delta_y = T::splat(gamma(5)) * (max_yt + max_zt);
    let delta_e = T::splat(2.0) * (T::splat(gamma(2)) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = T::abs_max3(e[0], e[1], e[2]);
    T::splat(3.0) * (T::splat(gamma(3)) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_abs
}

/// Triangles per packet: eight single-precision lanes fill one AVX register.
pub const LANES: usize = 8;

/// Up to [`LANES`] triangles in structure-of-arrays form, for testing one ray against all of them
/// at once (`intersect_packet`). Small scenes test every packet instead of traversing a BVH.
#[derive(Clone, Debug)]
pub struct TrianglePacket {
    /// Coordinate `a` of vertex `k`, lane by lane: `v[3k + a]`. An empty lane holds NaN, which
    /// no ray hits.
    v: [Lanes; 9],
    /// The primitive of each lane (`NO_PRIM` for an empty one).
    pub prim: [u32; LANES],
}

impl TrianglePacket {
    /// Packs `(primitive, vertices)` pairs, [`LANES`] to a packet.
    #[must_use]
    pub fn pack(triangles: &[(u32, [Vec3A; 3])]) -> Vec<TrianglePacket> {
        let coords: Vec<[f32; 9]> = triangles.iter().map(|(_, p)| std::array::from_fn(|c| p[c / 3][c % 3])).collect();
        let prims: Vec<[u32; 1]> = triangles.iter().map(|&(i, _)| [i]).collect();
        soa(&coords, f32::NAN).into_iter().zip(soa(&prims, NO_PRIM)).map(|(v, [prim])| TrianglePacket { v: v.map(Lanes::from), prim }).collect()
    }
}

/// Items of `N` values each in structure-of-arrays form, [`LANES`] items to a block: value `c` of
/// item `i` of a block is `block[c][i]`, and `empty` fills the lanes past the last item.
fn soa<T: Copy, const N: usize>(items: &[[T; N]], empty: T) -> Vec<[[T; LANES]; N]> {
    items
        .chunks(LANES)
        .map(|chunk| {
            let mut block = [[empty; LANES]; N];
            for (i, item) in chunk.iter().enumerate() {
                for (c, &x) in item.iter().enumerate() {
                    block[c][i] = x;
                }
            }
            block
        })
        .collect()
}

/// Half-spaces `n · p ≥ d`, [`LANES`] to a packet, tested at once.
#[derive(Clone, Debug, Default)]
pub struct HalfSpaces {
    /// Per packet: the normals' x, y and z, and d. An empty lane has n = 0 and d = 0, which every
    /// point satisfies (0 ≥ −eps).
    planes: Vec<[Lanes; 4]>,
}

impl HalfSpaces {
    #[must_use]
    pub fn new(planes: &[(Vec3A, f32)]) -> Self {
        let items: Vec<[f32; 4]> = planes.iter().map(|(n, d)| [n.x, n.y, n.z, *d]).collect();
        let mut packed: Vec<[Lanes; 4]> = soa(&items, 0.0).into_iter().map(|b| b.map(Lanes::from)).collect();
        // An empty lane's d = −∞ puts every point in front of it, by any margin.
        if let (Some(last), used @ 1..) = (packed.last_mut(), planes.len() % LANES) {
            let mut d = last[3].to_array();
            d[used..].fill(f32::NEG_INFINITY);
            last[3] = d.into();
        }
        HalfSpaces { planes: packed }
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.planes.is_empty()
    }

    /// Whether no plane's faces can be met on the segment from `o` along unit `d` to `e`: both ends
    /// lie in front of every plane by more than `margin` (so all of the segment does), or, for a
    /// plane whose bit is set in `exact`, `o` lies in front of it and `d` points away from it.
    ///
    /// `exact` may name only planes along an axis whose faces lie exactly on them: there the two
    /// tests are exact (n · o − d is one subtraction, rounded with its sign kept), the ray never
    /// reaches the plane, and the conservative bound on t of the triangle test rejects its faces
    /// (pbrt-v3 §3.9.6). The faces of the other planes lie within `margin` less 4 `hull_eps` of
    /// their plane, which leaves the rounding of the ends and of both distances far behind.
    #[must_use]
    #[inline(always)]
    pub fn segment_inside(&self, o: Vec3A, d: Vec3A, e: Vec3A, margin: f32, exact: u32) -> bool {
        let m = Lanes::splat(margin);
        self.planes.iter().enumerate().all(|(k, pl)| {
            let (so, se) = (normal_dot(pl, o) - pl[3], normal_dot(pl, e) - pl[3]);
            let inside = (so.simd_gt(m) & se.simd_gt(m)).to_bitmask();
            let away = (so.simd_gt(Lanes::ZERO) & normal_dot(pl, d).simd_gt(Lanes::ZERO)).to_bitmask() & exact.checked_shr((LANES * k) as u32).unwrap_or(0);
            (inside | away) & 0xff == 0xff
        })
    }

    /// Whether the point lies in every half-space, or outside one by at most `eps`.
    #[must_use]
    #[inline(always)]
    pub fn contains(&self, p: Vec3A, eps: f32) -> bool {
        let lo = Lanes::splat(-eps);
        self.planes.iter().all(|pl| (normal_dot(pl, p) - pl[3]).simd_ge(lo).all())
    }
}

/// n · v for each plane of a packet of [`HalfSpaces`].
#[inline(always)]
fn normal_dot(pl: &[Lanes; 4], v: Vec3A) -> Lanes {
    pl[0] * Lanes::splat(v.x) + pl[1] * Lanes::splat(v.y) + pl[2] * Lanes::splat(v.z)
}

/// `intersect_triangle` for every lane of a packet at once: the lanes hit before `t_max`, their
/// distances and barycentrics.
///
/// Lane for lane it is the same arithmetic as the scalar test, in the same order, so the same
/// distances and barycentrics to the bit; the rejections become one acceptance mask, which also
/// rejects NaN (the empty lanes). The last test, the conservative bound on t that keeps a ray from
/// hitting the surface it leaves, is made only when some lane passed the others.
#[must_use]
#[inline(always)]
pub fn intersect_packet(ray: &Ray, sh: &RayShear, pk: &TrianglePacket, t_max: f32) -> PacketHits {
    let (kx, ky, kz) = (sh.kx, sh.ky, sh.kz);
    let o = ray.o.to_array();
    let (sx, sy, sz) = (Lanes::splat(sh.s.x), Lanes::splat(sh.s.y), Lanes::splat(sh.s.z));
    // Vertex k relative to the ray origin on the permuted axes, sheared: (x, y) and the unsheared z.
    let vertex = |k: usize| {
        let c = |axis: usize| pk.v[3 * k + axis] - Lanes::splat(o[axis]);
        let z = c(kz);
        (c(kx) - sx * z, c(ky) - sy * z, z)
    };
    let ((ax, ay, az), (bx, by, bz), (cx, cy, cz)) = (vertex(0), vertex(1), vertex(2));
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    let zero = Lanes::ZERO;
    // Edge functions of exactly zero are recomputed in double precision, as in the scalar test.
    let zeros = (u.simd_eq(zero) | v.simd_eq(zero) | w.simd_eq(zero)).to_bitmask();
    if zeros != 0 {
        let (mut ua, mut va, mut wa) = (u.to_array(), v.to_array(), w.to_array());
        let e = [ax, ay, bx, by, cx, cy].map(Lanes::to_array);
        for i in (0..LANES).filter(|i| zeros >> i & 1 != 0) {
            let [ax, ay, bx, by, cx, cy] = e.map(|c| c[i] as f64);
            ua[i] = (cx * by - cy * bx) as f32;
            va[i] = (ax * cy - ay * cx) as f32;
            wa[i] = (bx * ay - by * ax) as f32;
        }
        (u, v, w) = (ua.into(), va.into(), wa.into());
    }
    // Inside the triangle or on its edges: not two edge functions of opposite signs.
    let (lo, hi) = (u.fast_min(v).fast_min(w), u.fast_max(v).fast_max(w));
    let outside = lo.simd_lt(zero) & hi.simd_gt(zero);
    let det = u + v + w;
    let (az, bz, cz) = (sz * az, sz * bz, sz * cz);
    let tt = u * az + v * bz + w * cz;
    // With the sign of det moved onto tt (exact), the range test 0 < tt/det ≤ t_max of either sign.
    let sign = det & Lanes::splat(-0.0);
    let (tt_s, det_abs) = (tt ^ sign, det.abs());
    let in_range = tt_s.simd_gt(zero) & tt_s.simd_le(Lanes::splat(t_max) * det_abs);
    let mut hits = (in_range & !outside).to_bitmask();
    if hits != 0 {
        for (i, &p) in pk.prim.iter().enumerate() {
            if ray.skips(p) {
                hits &= !(1 << i);
            }
        }
    }
    // Most packets are missed: the division and the bound are made only for one that is hit.
    let (mut inv, mut t) = (Lanes::ZERO, Lanes::ZERO);
    if hits != 0 {
        inv = Lanes::ONE / det;
        t = tt * inv;
        // The last test of `intersect_triangle`: t conservatively greater than zero.
        let bound = delta_t([ax, bx, cx], [ay, by, cy], [az, bz, cz], [u, v, w], inv.abs());
        hits &= !t.simd_le(bound).to_bitmask();
    }
    PacketHits { hits, t, inv, u, v, w }
}

/// What [`intersect_packet`] finds: the lanes that pass every test of `intersect_triangle`, their
/// distances, and what their barycentrics are made from.
#[derive(Clone, Copy, Debug)]
pub struct PacketHits {
    /// Bit i: lane i is hit.
    pub hits: u32,
    t: Lanes,
    /// 1 / det and the edge functions: barycentric k of a lane is its edge function k times 1 / det.
    inv: Lanes,
    u: Lanes,
    v: Lanes,
    w: Lanes,
}

impl PacketHits {
    /// The nearest lane hit (the first of equals) and its distance.
    #[must_use]
    #[inline(always)]
    pub fn nearest(&self) -> Option<(usize, f32)> {
        if self.hits == 0 {
            return None;
        }
        let t = self.t.to_array();
        let mut best = self.hits.trailing_zeros() as usize;
        let mut rest = self.hits & (self.hits - 1);
        while rest != 0 {
            let i = rest.trailing_zeros() as usize;
            if t[i] < t[best] {
                best = i;
            }
            rest &= rest - 1;
        }
        Some((best, t[best]))
    }

    /// The barycentrics of lane `i`, as `intersect_triangle` gives them.
    #[must_use]
    #[inline(always)]
    pub fn barycentrics(&self, i: usize) -> [f32; 3] {
        let inv = self.inv.to_array()[i];
        [self.u.to_array()[i] * inv, self.v.to_array()[i] * inv, self.w.to_array()[i] * inv]
    }
}

/// A hit point on a triangle from barycentrics, with its absolute error bound (pbrt-v3 eq. 3.12).
#[must_use]
pub fn triangle_point(p: &[Vec3A; 3], b: [f32; 3]) -> (Vec3A, Vec3A) {
    let q = b[0] * p[0] + b[1] * p[1] + b[2] * p[2];
    let err = gamma(7) * ((b[0] * p[0]).abs() + (b[1] * p[1]).abs() + (b[2] * p[2]).abs());
    (q, err)
}

/// Ray–sphere intersection. `on_sphere` says the ray starts on this sphere: then it can only hit it
/// again on the far side, and only if it points inwards.
#[must_use]
#[inline(always)]
pub fn intersect_sphere(ray: &Ray, centre: Vec3A, radius: f32, t_max: f32, on_sphere: bool) -> Option<f32> {
    let f = ray.o - centre;
    let bh = f.dot(ray.d); // half of b in t² + 2 bh t + c = 0
    if on_sphere && bh >= 0.0 {
        return None;
    }
    // Ray Tracing Gems ch. 7, eq. (8): the discriminant from the perpendicular distance, not b² − c.
    let l = f - bh * ray.d;
    let r2 = radius * radius;
    let disc = r2 - l.length_squared();
    if disc < 0.0 {
        return None;
    }
    let c = f.length_squared() - r2;
    let q = -bh - disc.sqrt().copysign(bh);
    let (t0, t1) = {
        let x0 = if q != 0.0 { c / q } else { 0.0 };
        let x1 = q;
        if x0 < x1 { (x0, x1) } else { (x1, x0) }
    };
    if on_sphere {
        return (t1 > 0.0 && t1 < t_max).then_some(t1);
    }
    // The root's own rounding error is bounded by a few ulps of the terms it came from.
    let eps = gamma(8) * (f.length() + radius);
    if t0 > eps && t0 < t_max {
        Some(t0)
    } else if t1 > eps && t1 < t_max {
        Some(t1)
    } else {
        None
    }
}

/// A sphere hit point reprojected onto the surface, with its error bound (pbrt-v3 §3.9.4), and
/// the outward unit normal there: the direction from the centre, which the reprojection computes
/// anyway. pbrt scales by r/|x| and bounds the result by γ₅|p|; here x·(1/|x|)·r rounds once more,
/// so the bound is γ₆.
#[must_use]
pub fn sphere_point(ray: &Ray, t: f32, centre: Vec3A, radius: f32) -> (Vec3A, Vec3A, Vec3A) {
    let local = (ray.o - centre) + t * ray.d;
    let len = local.length();
    let n = if len > 0.0 { local * (1.0 / len) } else { Vec3A::Z };
    let local = n * radius;
    let p = centre + local;
    let err = gamma(6) * local.abs() + gamma(2) * (centre.abs() + local.abs());
    (p, err, n)
}

/// 1 + 2γ₃, the widening factor of the slab test's far distances.
#[inline(always)]
#[must_use]
pub fn gamma_slab() -> f32 {
    1.0 + 2.0 * gamma(3)
}
