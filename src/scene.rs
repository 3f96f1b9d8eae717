//! The built scene: primitives in a BVH, materials, lights chosen by power, the camera; ray queries;
//! and the analysis of which kinds of light path the scene can produce (`SceneInfo`).

use crate::bsdf::{Bsdf, Lobe, Material, Model};
use crate::bvh::Bvh;
use crate::camera::Camera;
use crate::geometry::{
    intersect_packet, intersect_sphere, intersect_triangle, sphere_point, triangle_point, Aabb, Ray, RayShear, TrianglePacket, HalfSpaces,
    NO_PRIM,
};
use crate::light::{Light, Target};
use crate::math::{offset_ray_origin, unit};
use crate::sampling::Distribution1D;
use glam::Vec3A;
use std::cell::Cell;

/// No light.
pub const NO_LIGHT: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
pub enum Shape {
    Triangle { p: [Vec3A; 3] },
    Sphere { centre: Vec3A, radius: f32, inward: bool },
}

/// A primitive with its attributes.
#[derive(Clone, Copy, Debug)]
pub struct Primitive {
    pub shape: Shape,
    pub material: u32,
    pub light: u32,
    /// Index into the vertex-normal table, or `u32::MAX`.
    pub normals: u32,
}

impl Primitive {
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        match self.shape {
            Shape::Triangle { p } => Aabb::EMPTY.grow(p[0]).grow(p[1]).grow(p[2]),
            Shape::Sphere { centre, radius, .. } => Aabb { min: centre - Vec3A::splat(radius), max: centre + Vec3A::splat(radius) },
        }
    }
}

/// A point where a ray met a surface.
#[derive(Clone, Copy, Debug)]
pub struct Intersection {
    pub p: Vec3A,
    /// Absolute error bound of `p`, per axis.
    pub err: Vec3A,
    /// Geometric normal of the front side (the side light is emitted to, the side a one-sided
    /// surface reflects on).
    pub ng: Vec3A,
    /// Shading normal, on the same side as `ng`.
    pub ns: Vec3A,
    pub t: f32,
    pub prim: u32,
    pub material: u32,
    pub light: u32,
    /// Unit direction back along the ray.
    pub wo: Vec3A,
}

impl Intersection {
    /// A ray leaving this point in direction `d`.
    #[must_use]
    pub fn spawn(&self, d: Vec3A) -> Ray {
        let o = offset_ray_origin(self.p, self.err, self.ng, d);
        Ray { o, d, t_max: f32::INFINITY, skip: [self.prim, NO_PRIM] }
    }

    /// The geometric normal on the side of `wo`, the side the point is seen from.
    #[must_use]
    #[inline]
    pub fn facing_normal(&self) -> Vec3A {
        if self.wo.dot(self.ng) >= 0.0 { self.ng } else { -self.ng }
    }

    /// The emitter this point lies on, if any.
    #[must_use]
    pub fn light(&self) -> Option<u32> {
        (self.light != NO_LIGHT).then_some(self.light)
    }
}

/// Which kinds of light path a scene can produce, and so which work can be skipped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneInfo {
    pub triangles: usize,
    pub spheres: usize,
    pub area_lights: usize,
    pub point_lights: usize,
    pub directional_lights: usize,
    pub background: bool,
    pub diffuse: bool,
    pub glossy: bool,
    pub specular: bool,
    /// Triangles on the scene's hull (all the scene on one side of their plane), which shadow
    /// rays between points inside it skip; counted where rays skip the BVH.
    pub hull_faces: usize,
    /// Glass spheres that rays entering them cross without a search (see `EmptyBall`).
    pub empty_balls: usize,
    /// Every surface point counts as inside the hull: a shadow ray's end on a surface needs no test.
    pub surfaces_inside: bool,
    /// Closest hits skip the hull faces where the ray reaches a sphere through the hull's inside.
    pub spheres_past_hull: bool,
}

impl SceneInfo {
    /// Lights a ray can hit (area lights, background): only then do BSDF-sampled rays need emitter
    /// lookups and MIS against light sampling.
    #[must_use]
    pub fn has_hittable_lights(&self) -> bool {
        self.area_lights > 0 || self.background
    }
    #[must_use]
    pub fn has_delta_lights(&self) -> bool {
        self.point_lights + self.directional_lights > 0
    }
    /// Caustics, L S+ (D|G) paths, and with them S (D|G) S sub-paths: given specular surfaces and
    /// something that scatters diffusely or glossily.
    #[must_use]
    pub fn has_caustics(&self) -> bool {
        self.specular && (self.diffuse || self.glossy)
    }

    /// Whether a light subpath can add anything to the image. Its vertices count only where they can
    /// be joined: a diffuse or glossy vertex (connected to the camera or to a camera vertex, or
    /// merged with one), or an area light's own surface point, which the pinhole may see (s = 1,
    /// t = 1). With neither, every light path ends ... S E or in the void, and a pinhole has no
    /// technique for those: light tracing and the light subpaths of BDPT, BPM and VCM are skipped.
    #[must_use]
    pub fn light_paths_contribute(&self) -> bool {
        self.diffuse || self.glossy || self.area_lights > 0
    }

    /// A human-readable report, deterministic (snapshot-tested).
    #[must_use]
    pub fn report(&self) -> String {
        let yes = |b: bool| if b { "yes" } else { "no" };
        let mut s = String::new();
        s += &format!("geometry: {} triangles, {} spheres\n", self.triangles, self.spheres);
        s += &format!(
            "lights: {} area (triangles/spheres), {} point, {} directional, background: {}\n",
            self.area_lights,
            self.point_lights,
            self.directional_lights,
            yes(self.background)
        );
        s += &format!(
            "surfaces: diffuse {}, glossy {}, specular {}\n",
            yes(self.diffuse),
            yes(self.glossy),
            yes(self.specular)
        );
        s += "light paths (Heckbert's grammar, E eye, L light, D diffuse, G glossy, S specular):\n";
        s += &format!("  caustics L S+ (D|G) ... E: {}\n", yes(self.has_caustics()));
        s += &format!("  S (D|G) S sub-paths: {}\n", yes(self.has_caustics()));
        let only_delta = !self.has_hittable_lights() && self.has_delta_lights();
        s += &format!("  lights reachable by BSDF sampling: {}\n", yes(self.has_hittable_lights()));
        if self.specular {
            s += "  paths ending ... S E (mirrors and glass seen by the pinhole): no light path can be joined to the camera there\n";
        }
        if only_delta && self.specular {
            s += "  only delta lights and a pinhole: L S+ (D|G) S+ E paths (e.g. caustics seen in a mirror or through water) cannot be sampled from either end nor joined by a segment\n";
        }
        s += "work the engine skips:\n";
        let mut skipped = 0;
        if self.triangles + self.spheres <= crate::bvh::BRUTE_FORCE_MAX {
            s += &format!("  ray casting: BVH traversal ({} primitives are tested directly, triangles eight at a time)\n", self.triangles + self.spheres);
            skipped += 1;
            if self.hull_faces > 0 {
                let ends = if self.surfaces_inside { " (every point on a surface is)" } else { "" };
                s += &format!("  shadow rays: the {} hull faces, between two points inside the hull{ends}\n", self.hull_faces);
            }
            if self.spheres_past_hull {
                s += "  rays that reach a sphere through the inside of the hull: the hull faces\n";
            }
        }
        if self.empty_balls > 0 {
            s += &format!("  rays entering a glass sphere: the search, in the {} no other primitive reaches into (the far side is the hit)\n", self.empty_balls);
            skipped += 1;
        }
        if skipped == 0 {
            s += "  nothing\n";
        }
        s
    }
}

thread_local! {
    static RAYS: Cell<u64> = const { Cell::new(0) };
}

/// Rays traced by this thread since the last call (for the render summary).
pub fn take_ray_count() -> u64 {
    RAYS.with(|c| c.replace(0))
}

#[inline]
fn count_ray() {
    RAYS.with(|c| c.set(c.get() + 1));
}

/// The scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub camera: Camera,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub light_distribution: Distribution1D,
    /// Index of the background light, if any.
    pub background: Option<u32>,
    pub bounds: Aabb,
    pub bound_centre: Vec3A,
    pub bound_radius: f32,
    pub info: SceneInfo,
    /// Default maximum path length from the scene file.
    pub max_length: Option<u32>,
    /// The exact value of every pixel, where the scene file gives one (furnace scenes): references
    /// and benchmarks use it instead of a rendered reference.
    pub analytic: Option<Vec3A>,
    prims: Vec<Primitive>,
    /// Unit geometric normal of each triangle (zero for spheres), computed once.
    geometric_normals: Vec<Vec3A>,
    normals: Vec<[Vec3A; 3]>,
    bvh: Bvh,
    /// Where rays skip the BVH: every triangle in packets, and the other primitives' indices.
    direct: Direct,
    /// The glass spheres no other primitive reaches into: a ray into one finds its far side
    /// without a search (`Scene::through_ball`).
    balls: Vec<EmptyBall>,
}

/// A sphere whose ball no other primitive enters except through the planes in `planes`: a ray
/// that leaves the sphere inwards meets nothing before the sphere's far side if both ends of the
/// chord lie in front of every such plane by more than `eps` (the chord is straight, so all of
/// it does then).
#[derive(Clone, Debug)]
struct EmptyBall {
    prim: u32,
    centre: Vec3A,
    radius: f32,
    /// `n · x = d`, with the centre in front: the triangles' planes that pass within
    /// `radius + eps` of the centre (a floor the sphere rests on).
    planes: Vec<(Vec3A, f32)>,
    eps: f32,
}

/// Spheres with more planes near them than this are searched as usual.
const BALL_PLANES_MAX: usize = 4;

/// At most this many empty balls are kept (each ray looks its sphere up among them), and none
/// are looked for where glass spheres times primitives exceed `BALL_WORK_MAX` (the search costs
/// that much).
const BALLS_MAX: usize = 8;
const BALL_WORK_MAX: usize = 1 << 24;

/// The glass spheres of `prims` (the only ones rays enter) that are empty balls, with the
/// planes that reach them (see [`EmptyBall`]). `eps` is far above the rounding of points
/// computed on the scene's surfaces.
fn empty_balls(prims: &[Primitive], materials: &[Material], eps: f32) -> Vec<EmptyBall> {
    let glass = |prim: &Primitive| matches!(prim.shape, Shape::Sphere { .. }) && matches!(materials[prim.material as usize].model, Model::Dielectric { .. });
    let mut balls = Vec::new();
    if prims.iter().filter(|p| glass(p)).count().saturating_mul(prims.len()) > BALL_WORK_MAX {
        return balls;
    }
    for (i, prim) in prims.iter().enumerate() {
        let Shape::Sphere { centre, radius, .. } = prim.shape else { continue };
        if !glass(prim) || balls.len() == BALLS_MAX {
            continue;
        }
        let mut planes: Vec<(Vec3A, f32)> = Vec::new();
        let mut empty = true;
        for (j, other) in prims.iter().enumerate() {
            if !empty {
                break;
            }
            if j == i {
                continue;
            }
            match other.shape {
                Shape::Triangle { p } => {
                    let Some((n, d)) = triangle_plane(p) else { continue }; // degenerate: no ray hits it
                    let (n, d) = if n.dot(centre) >= d { (n, d) } else { (-n, -d) };
                    if n.dot(centre) - d < radius + eps && !planes.iter().any(|&(m, e)| m == n && e == d) {
                        planes.push((n, d));
                        empty &= planes.len() <= BALL_PLANES_MAX;
                    }
                }
                Shape::Sphere { centre: c, radius: r, .. } => {
                    // Apart, or this ball inside the other sphere, with `eps` to spare (a sphere
                    // inside this one would be in the way of its chords).
                    let dist = (c - centre).length();
                    empty &= dist >= radius + r + eps || r - dist >= radius + eps;
                }
            }
        }
        if empty {
            balls.push(EmptyBall { prim: i as u32, centre, radius, planes, eps });
        }
    }
    balls
}

/// The primitives as brute force tests them: triangles eight at a time, spheres one by one.
#[derive(Clone, Debug, Default)]
struct Direct {
    packets: Vec<TrianglePacket>,
    spheres: Vec<u32>,
    /// The half-spaces in front of the hull faces: triangles with all the scene on one side of
    /// their plane (a closed box's walls). A segment between two points inside all of them lies
    /// inside, so it cannot cross a hull face: shadow rays then test only `inner_packets`.
    hull: HalfSpaces,
    inner_packets: Vec<TrianglePacket>,
    hull_faces: usize,
    /// How far outside a half-space a point may lie and still count as inside: 2⁻¹⁸ of the
    /// scene's size (32 ulps of its largest coordinates), above the rounding of points computed
    /// on its surfaces.
    hull_eps: f32,
    /// Every point computed on a surface of the scene, moved off it by `offset_ray_origin`,
    /// counts as inside the hull (see [`surfaces_inside`]): a shadow ray's end on a primitive
    /// (named in its `skip`) needs no test.
    surfaces_inside: bool,
    /// For the closest hit of a ray that reaches a sphere first: how far in front of a hull plane
    /// the ray's two ends must lie for no hull face to be in the way (the faces' largest distance
    /// from their plane, plus 4 `hull_eps`); 0 where there is no hull or it has more than 32 planes.
    clear_margin: f32,
    /// A bit for each hull plane that is one of the axes' and has all its faces exactly on it (a
    /// box's walls): a ray in front of it that points away can meet none of them (see
    /// [`HalfSpaces::segment_inside`]).
    exact_planes: u32,
}

/// How far from a surface a point computed on it may lie, with room to spare: 2⁻¹⁸ of the scene's
/// size (32 ulps of its largest coordinates).
fn surface_eps(bound_radius: f32) -> f32 {
    bound_radius * (-18.0f32).exp2()
}

/// Scenes with more primitives than this skip the search for hull faces (it costs n²).
const HULL_MAX: usize = 256;

impl Direct {
    fn new(prims: &[Primitive], bound_radius: f32) -> Self {
        let hull_eps = surface_eps(bound_radius);
        let mut triangles = Vec::new();
        let mut inner = Vec::new();
        let mut spheres = Vec::new();
        let mut planes: Vec<(Vec3A, f32)> = Vec::new();
        // (primitive, plane) of every hull face.
        let mut faces: Vec<(usize, usize)> = Vec::new();
        for (i, prim) in prims.iter().enumerate() {
            match prim.shape {
                Shape::Triangle { p } => {
                    triangles.push((i as u32, p));
                    match (prims.len() <= HULL_MAX).then(|| hull_plane(prims, p, hull_eps)).flatten() {
                        Some((n, d)) => {
                            let k = planes.iter().position(|&(m, e)| (m - n).abs().max_element() < 1e-6 && (e - d).abs() <= hull_eps).unwrap_or_else(|| {
                                planes.push((n, d));
                                planes.len() - 1
                            });
                            faces.push((i, k));
                        }
                        None => inner.push((i as u32, p)),
                    }
                }
                Shape::Sphere { .. } => spheres.push(i as u32),
            }
        }
        // The faces' largest distance from their plane, and which planes (along an axis: one
        // component ±1, the others 0) have all their faces exactly on them.
        let mut apart = 0.0f32;
        let mut exact: Vec<bool> = planes.iter().map(|&(n, _)| n.abs().max_element() == 1.0 && n.abs().element_sum() == 1.0).collect();
        for &(i, k) in &faces {
            let Shape::Triangle { p } = prims[i].shape else { continue };
            let (n, d) = planes[k];
            for v in p {
                apart = apart.max((n.dot(v) - d).abs());
                exact[k] &= n.dot(v) == d;
            }
        }
        let few = !planes.is_empty() && planes.len() <= 32;
        Direct {
            surfaces_inside: !planes.is_empty() && surfaces_inside(prims, &planes, hull_eps),
            clear_margin: if few { apart + 4.0 * hull_eps } else { 0.0 },
            exact_planes: if few { exact.iter().enumerate().map(|(k, &x)| u32::from(x) << k).sum() } else { 0 },
            hull_faces: triangles.len() - inner.len(),
            packets: TrianglePacket::pack(&triangles),
            spheres,
            hull: HalfSpaces::new(&planes),
            inner_packets: TrianglePacket::pack(&inner),
            hull_eps,
        }
    }
}

/// Whether every point computed on a primitive, and moved off it by `offset_ray_origin`, lies in
/// every half-space `n · x ≥ d` of `planes` or outside one by at most `eps`. The primitives lie
/// outside by at most `outside` (the hull faces were found with a tolerance, and a sphere may rest
/// on one), and a computed point strays from its primitive by less than 16 ulps of the scene's
/// largest coordinate: the rounding of the barycentric point, γ₇ of it (pbrt-v3 eq. 3.12), and of a
/// sphere's point, below γ₇ too (pbrt-v3 §3.9.4), at most √3 times that again along the normal from
/// the offset, and its bump of one ulp.
fn surfaces_inside(prims: &[Primitive], planes: &[(Vec3A, f32)], eps: f32) -> bool {
    let bounds = prims.iter().fold(Aabb::EMPTY, |b, p| b.union(p.bounds()));
    let coord = bounds.min.abs().max(bounds.max.abs()).max_element();
    let mut outside = 0.0f32;
    for &(n, d) in planes {
        for prim in prims {
            let depth = match prim.shape {
                Shape::Triangle { p } => p.iter().map(|&v| d - n.dot(v)).fold(f32::NEG_INFINITY, f32::max),
                Shape::Sphere { centre, radius, .. } => d - (n.dot(centre) - radius),
            };
            outside = outside.max(depth);
        }
    }
    outside + 16.0 * f32::EPSILON * coord <= eps
}

/// The plane `n · x = d` of triangle `p` (unit `n`, the winding's side), if it is not degenerate.
fn triangle_plane(p: [Vec3A; 3]) -> Option<(Vec3A, f32)> {
    let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
    (n != Vec3A::ZERO).then(|| (n, n.dot(p[0])))
}

/// The plane `n · x = d` of triangle `p`, oriented so that every primitive lies on its front
/// (within `eps`), if one orientation does: then the triangle is a hull face.
fn hull_plane(prims: &[Primitive], p: [Vec3A; 3], eps: f32) -> Option<(Vec3A, f32)> {
    let (n, d) = triangle_plane(p)?;
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for prim in prims {
        match prim.shape {
            Shape::Triangle { p: q } => {
                for v in q {
                    lo = lo.min(n.dot(v) - d);
                    hi = hi.max(n.dot(v) - d);
                }
            }
            Shape::Sphere { centre, radius, .. } => {
                lo = lo.min(n.dot(centre) - d - radius);
                hi = hi.max(n.dot(centre) - d + radius);
            }
        }
    }
    if lo >= -eps {
        Some((n, d))
    } else if hi <= eps {
        Some((-n, -d))
    } else {
        None
    }
}

/// What a scene is built from (the loader fills this; tests may too).
#[derive(Clone, Debug, Default)]
pub struct SceneBuilder {
    pub materials: Vec<Material>,
    pub prims: Vec<Primitive>,
    /// Emission radiance per primitive index (zero = not emissive).
    pub emission: Vec<Vec3A>,
    pub normals: Vec<[Vec3A; 3]>,
    pub lights: Vec<Light>,
    pub max_length: Option<u32>,
    pub analytic: Option<Vec3A>,
}

impl SceneBuilder {
    pub fn add(&mut self, shape: Shape, material: u32, emission: Vec3A, normals: Option<[Vec3A; 3]>) {
        let n = match normals {
            Some(n) => {
                self.normals.push(n);
                (self.normals.len() - 1) as u32
            }
            None => u32::MAX,
        };
        self.prims.push(Primitive { shape, material, light: NO_LIGHT, normals: n });
        self.emission.push(emission);
    }

    #[must_use]
    pub fn build(self, camera: Camera) -> Scene {
        let bounds_list: Vec<Aabb> = self.prims.iter().map(Primitive::bounds).collect();
        let bvh = Bvh::build(&bounds_list);
        let mut prims: Vec<Primitive> = bvh.order.iter().map(|&i| self.prims[i as usize]).collect();
        let emission: Vec<Vec3A> = bvh.order.iter().map(|&i| self.emission[i as usize]).collect();
        let bounds = bounds_list.iter().fold(Aabb::EMPTY, |a, b| a.union(*b));
        let (bound_centre, bound_radius) = if bounds.is_empty() {
            (Vec3A::ZERO, 1.0)
        } else {
            (bounds.centre(), (0.5 * bounds.extent().length()).max(1e-6) * 1.0001)
        };
        let mut lights = Vec::new();
        let mut info = SceneInfo::default();
        for (i, (prim, &e)) in prims.iter_mut().zip(&emission).enumerate() {
            match prim.shape {
                Shape::Triangle { .. } => info.triangles += 1,
                Shape::Sphere { .. } => info.spheres += 1,
            }
            if e.max_element() > 0.0 {
                prim.light = lights.len() as u32;
                lights.push(match prim.shape {
                    Shape::Triangle { p } => {
                        let c = (p[1] - p[0]).cross(p[2] - p[0]);
                        Light::Triangle { prim: i as u32, p, n: unit(c), area: 0.5 * c.length(), radiance: e }
                    }
                    Shape::Sphere { centre, radius, inward } => {
                        Light::Sphere { prim: i as u32, centre, radius, inward, radiance: e }
                    }
                });
                info.area_lights += 1;
            }
        }
        let mut background = None;
        for l in self.lights {
            match l {
                Light::Point { .. } => info.point_lights += 1,
                Light::Directional { .. } => info.directional_lights += 1,
                Light::Background { .. } => {
                    info.background = true;
                    background = Some(lights.len() as u32);
                }
                _ => {}
            }
            lights.push(l);
        }
        let used: std::collections::BTreeSet<u32> = prims.iter().map(|p| p.material).collect();
        for &m in &used {
            for lobe in self.materials[m as usize].lobes() {
                match lobe {
                    Lobe::Diffuse => info.diffuse = true,
                    Lobe::Glossy => info.glossy = true,
                    Lobe::Specular => info.specular = true,
                }
            }
        }
        let powers: Vec<f32> = lights.iter().map(|l| crate::math::average(l.power(bound_radius))).collect();
        let geometric_normals = prims
            .iter()
            .map(|p| match p.shape {
                Shape::Triangle { p: v } => unit((v[1] - v[0]).cross(v[2] - v[0])),
                Shape::Sphere { .. } => Vec3A::ZERO,
            })
            .collect();
        let direct = if bvh.brute_force { Direct::new(&prims, bound_radius) } else { Direct::default() };
        info.hull_faces = direct.hull_faces;
        info.surfaces_inside = direct.surfaces_inside;
        info.spheres_past_hull = direct.clear_margin > 0.0 && !direct.spheres.is_empty();
        let balls = empty_balls(&prims, &self.materials, surface_eps(bound_radius));
        info.empty_balls = balls.len();
        Scene {
            camera,
            geometric_normals,
            materials: self.materials,
            light_distribution: Distribution1D::new(&powers),
            lights,
            background,
            bounds,
            bound_centre,
            bound_radius,
            info,
            max_length: self.max_length,
            analytic: self.analytic,
            normals: self.normals,
            direct,
            balls,
            prims,
            bvh,
        }
    }
}

impl Scene {
    /// The primitives, in BVH order (for drawing the scene: `diagram.rs`).
    #[must_use]
    pub fn primitives(&self) -> &[Primitive] {
        &self.prims
    }

    /// Whether rays test every primitive instead of traversing the BVH (scenes of at most
    /// `bvh::BRUTE_FORCE_MAX` primitives).
    #[must_use]
    pub fn brute_force(&self) -> bool {
        self.bvh.brute_force
    }

    /// Switches the crossing of empty balls without a search (`Scene::through_ball`) off or back
    /// on; for tests and measurements.
    pub fn set_empty_balls(&mut self, on: bool) {
        self.balls = if on { empty_balls(&self.prims, &self.materials, surface_eps(self.bound_radius)) } else { Vec::new() };
    }

    /// Forces (or forbids) testing every primitive; for tests and measurements.
    pub fn set_brute_force(&mut self, on: bool) {
        self.bvh.brute_force = on;
        if on && self.direct.packets.len() + self.direct.spheres.len() == 0 {
            self.direct = Direct::new(&self.prims, self.bound_radius);
        }
    }

    /// The closest hit along the ray.
    ///
    /// Inlined, so the caller builds the `Intersection` in place: returned from a call it would be
    /// copied out of the return slot with wide loads right after the callee's narrow stores, a
    /// store-forwarding stall on every ray. The search itself, [`Scene::closest_hit`], is not.
    #[must_use]
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<Intersection> {
        let (t, i, bary) = self.closest_hit(ray)?;
        Some(self.interaction(ray, t, i, bary))
    }

    /// The closest hit's distance, primitive and (for a triangle) barycentrics.
    ///
    /// The barycentrics travel as one `Vec3A`, moved whole in a 16-byte register: as three floats
    /// they were stored one at a time and copied out two at a time, and such a load cannot be
    /// forwarded from the stores (a stall on every ray).
    #[inline(never)]
    fn closest_hit(&self, ray: &Ray) -> Option<(f32, u32, Vec3A)> {
        count_ray();
        if let Some((t, i)) = self.through_ball(ray) {
            return Some((t, i, Vec3A::ZERO));
        }
        if self.bvh.brute_force {
            let (t, i, bary) = self.direct_closest(ray)?;
            return Some((t, i as u32, bary));
        }
        // The shear is made when the first triangle is tested (many rays reach only spheres' boxes).
        let mut sh = None;
        let mut bary = Vec3A::ZERO;
        let (t, i) = self.bvh.closest(ray, |i, t_max| {
            let (t, b) = self.hit_primitive(ray, &mut sh, i, t_max)?;
            bary = Vec3A::from_array(b);
            Some(t)
        })?;
        // `bary` holds the last triangle accepted, which is the closest (t only decreases).
        Some((t, i as u32, bary))
    }

    /// The far side of the empty ball the ray enters (it leaves sphere `skip[0]` inwards), when
    /// nothing else can lie on the chord (see [`EmptyBall`]): the hit the search would find, the
    /// same distance from the same test, without testing anything else.
    #[inline(always)]
    #[must_use]
    pub fn through_ball(&self, ray: &Ray) -> Option<(f32, u32)> {
        let ball = self.balls.iter().find(|b| b.prim == ray.skip[0])?;
        let t = intersect_sphere(ray, ball.centre, ball.radius, ray.t_max, true)?;
        let end = ray.o + ray.d * t;
        ball.planes.iter().all(|&(n, d)| n.dot(ray.o) - d > ball.eps && n.dot(end) - d > ball.eps).then_some((t, ball.prim))
    }

    /// The closest hit without the BVH: the triangles a packet at a time, then the spheres.
    #[inline(always)]
    fn direct_closest(&self, ray: &Ray) -> Option<(f32, usize, Vec3A)> {
        // The best hit so far in scalars, which stay in registers (an `Option` of it was kept in
        // memory, for the same stall).
        let (mut best, mut b0, mut b1, mut b2) = (usize::MAX, 0.0, 0.0, 0.0);
        let mut t_max = ray.t_max;
        let mut sh = None;
        // The spheres first: where the way to the nearest one lies inside the hull, no hull face
        // can be nearer, and only the other triangles are tested. Either way a triangle at the
        // same distance as the sphere wins, as it did when the triangles were tested first.
        if let Some((t, i)) = self.nearest_sphere(ray) {
            (t_max, best) = (t, i);
        }
        let d = &self.direct;
        let packets = if best != usize::MAX && self.hull_clear(ray, t_max) { &d.inner_packets } else { &d.packets };
        if !packets.is_empty() {
            let s = sh.insert(RayShear::new(ray.d));
            for pk in packets {
                let h = intersect_packet(ray, s, pk, t_max);
                if let Some((lane, t)) = h.nearest() {
                    t_max = t;
                    best = pk.prim[lane] as usize;
                    [b0, b1, b2] = h.barycentrics(lane);
                }
            }
        }
        (best != usize::MAX).then_some((t_max, best, Vec3A::new(b0, b1, b2)))
    }

    /// The nearest sphere `ray` hits before `ray.t_max` (the first of equals), without the BVH.
    #[inline(always)]
    fn nearest_sphere(&self, ray: &Ray) -> Option<(f32, usize)> {
        let mut best = None;
        let mut t_max = ray.t_max;
        for &i in &self.direct.spheres {
            // The sphere arm of `hit_primitive`, without its match (`spheres` holds only spheres).
            let Shape::Sphere { centre, radius, .. } = self.prims[i as usize].shape else { continue };
            if let Some(t) = intersect_sphere(ray, centre, radius, t_max, ray.skips(i)) {
                t_max = t;
                best = Some((t, i as usize));
            }
        }
        best
    }

    /// Whether the way from `ray.o` to the point `t` along the ray lies inside the hull, so that
    /// no hull face can be hit before it (see [`HalfSpaces::segment_inside`]).
    #[inline(always)]
    fn hull_clear(&self, ray: &Ray, t: f32) -> bool {
        let d = &self.direct;
        d.clear_margin > 0.0 && d.hull.segment_inside(ray.o, ray.d, ray.o + ray.d * t, d.clear_margin, d.exact_planes)
    }

    /// Whether the closest hit of `ray` skips the hull faces: it reaches a sphere first, through
    /// the inside of the hull (scenes tested without the BVH). For tests and measurements.
    #[must_use]
    pub fn skips_hull_faces(&self, ray: &Ray) -> bool {
        self.bvh.brute_force && self.through_ball(ray).is_none() && self.nearest_sphere(ray).is_some_and(|(t, _)| self.hull_clear(ray, t))
    }

    /// Switches the hull's two shortcuts off or back on, for tests and measurements: shadow rays
    /// that take an end on a surface to be inside the hull, and closest hits that skip the hull
    /// faces on the way to a sphere.
    pub fn set_hull_shortcuts(&mut self, on: bool) {
        if !on {
            self.direct.surfaces_inside = false;
            self.direct.clear_margin = 0.0;
        } else if self.bvh.brute_force {
            self.direct = Direct::new(&self.prims, self.bound_radius);
        }
    }

    /// The distance at which `ray` hits primitive `i` before `t_max`, if it does, with the
    /// barycentrics of the hit for a triangle (zeros for a sphere).
    #[inline(always)]
    fn hit_primitive(&self, ray: &Ray, sh: &mut Option<RayShear>, i: usize, t_max: f32) -> Option<(f32, [f32; 3])> {
        match self.prims[i].shape {
            Shape::Triangle { p } => {
                if ray.skips(i as u32) {
                    return None;
                }
                let h = intersect_triangle(ray, sh.get_or_insert_with(|| RayShear::new(ray.d)), &p, t_max)?;
                Some((h.t, h.b))
            }
            Shape::Sphere { centre, radius, .. } => intersect_sphere(ray, centre, radius, t_max, ray.skips(i as u32)).map(|t| (t, [0.0; 3])),
        }
    }

    #[inline(always)]
    fn interaction(&self, ray: &Ray, t: f32, prim: u32, bary: Vec3A) -> Intersection {
        let bary = bary.to_array();
        let pr = &self.prims[prim as usize];
        let (p, err, ng, ns) = match pr.shape {
            Shape::Triangle { p: v } => {
                let (p, err) = triangle_point(&v, bary);
                let mut ng = self.geometric_normals[prim as usize];
                let ns = if pr.normals != u32::MAX {
                    let n = self.normals[pr.normals as usize];
                    let ns = (bary[0] * n[0] + bary[1] * n[1] + bary[2] * n[2]).normalize_or_zero();
                    if ns == Vec3A::ZERO {
                        ng
                    } else {
                        // With vertex normals the shading normal defines the front side (pbrt-v3).
                        if ns.dot(ng) < 0.0 {
                            ng = -ng;
                        }
                        ns
                    }
                } else {
                    ng
                };
                (p, err, ng, ns)
            }
            Shape::Sphere { centre, radius, inward } => {
                let (p, err, n) = sphere_point(ray, t, centre, radius);
                let n = if inward { -n } else { n };
                (p, err, n, n)
            }
        };
        Intersection { p, err, ng, ns, t, prim, material: pr.material, light: pr.light, wo: -ray.d }
    }

    /// Is anything hit along the ray before `ray.t_max`?
    #[must_use]
    pub fn occluded(&self, ray: &Ray) -> bool {
        count_ray();
        let mut sh = None;
        if self.bvh.brute_force {
            // Between two points inside the hull no hull face can be in the way. An end on a
            // primitive (named in `skip`) is inside where every surface is.
            let d = &self.direct;
            let in_hull = |p: Vec3A, on: u32| (d.surfaces_inside && on != NO_PRIM) || d.hull.contains(p, d.hull_eps);
            let inside = ray.t_max.is_finite() && !d.hull.is_empty() && in_hull(ray.o, ray.skip[0]) && in_hull(ray.o + ray.d * ray.t_max, ray.skip[1]);
            let packets = if inside { &d.inner_packets } else { &d.packets };
            return d.spheres.iter().any(|&i| self.hit_primitive(ray, &mut sh, i as usize, ray.t_max).is_some())
                || packets.iter().any(|pk| intersect_packet(ray, sh.get_or_insert_with(|| RayShear::new(ray.d)), pk, ray.t_max).hits != 0);
        }
        self.bvh.any(ray, |i, t_max| self.hit_primitive(ray, &mut sh, i, t_max).is_some())
    }

    /// Whether the light sample's `target` (reached from `from` along `wi`) is visible: a shadow ray.
    #[must_use]
    pub fn unoccluded(&self, from: &Intersection, wi: Vec3A, target: &Target) -> bool {
        match *target {
            Target::Surface { p, err, n, prim } => {
                let o = offset_ray_origin(from.p, from.err, from.ng, p - from.p);
                let e = offset_ray_origin(p, err, n, o - p);
                self.segment_clear(o, e, [from.prim, prim])
            }
            Target::Point(p) => {
                let o = offset_ray_origin(from.p, from.err, from.ng, p - from.p);
                self.segment_clear(o, p, [from.prim, NO_PRIM])
            }
            Target::Infinite => !self.occluded(&from.spawn(wi)),
        }
    }

    /// Whether the open segment between two points is free of geometry (ignoring the primitives in
    /// `skip`, which the endpoints lie on: points computed on them, as `Intersection::p`, moved
    /// off them by `offset_ray_origin` or not; `NO_PRIM` for an end on none).
    #[must_use]
    pub fn segment_clear(&self, a: Vec3A, b: Vec3A, skip: [u32; 2]) -> bool {
        let v = b - a;
        let len = v.length();
        if !(len > 0.0) {
            return true;
        }
        let ray = Ray { o: a, d: v * (1.0 / len), t_max: len, skip };
        !self.occluded(&ray)
    }

    /// Probability of choosing light `l`.
    #[must_use]
    pub fn light_pmf(&self, l: u32) -> f32 {
        self.light_distribution.pmf(l as usize)
    }

    /// The BSDF at `hit`, oriented for the direction it was reached from (`hit.wo`); `None` on the
    /// back of a one-sided surface. Inlined, as [`Bsdf::new`] is.
    #[must_use]
    #[inline(always)]
    pub fn bsdf(&self, hit: &Intersection) -> Option<Bsdf<'_>> {
        Bsdf::new(&self.materials[hit.material as usize], hit.ng, hit.ns, hit.wo)
    }
}
