//! χ² goodness-of-fit tests for every sampling routine against the density it claims: the warps of
//! `src/sampling.rs`, `Distribution1D`, the BSDFs' `sample` against their `eval().pdf_w`, and the
//! lights' `sample_li` against `pdf_li` (and `sample_le`'s direction against its `pdf_w`).
//!
//! Method (Nori's `warptest`, pbrt-v3's `Chi2Test`): draw many samples from a fixed seed (so every run
//! is the same), histogram them — directions on a (cos θ, φ) grid around an axis, where a step in
//! cos θ is a step in solid angle; the disk on an (r², φ) grid of equal areas; the triangle on a grid
//! of barycentrics; discrete choices one cell per index — and compute each cell's expected count by
//! integrating the density over it numerically (nested adaptive Simpson, started on 8×8 sub-cells,
//! in the solid-angle measure dω = d(cos θ) dφ; a density's discontinuities — the horizon, the edges
//! of a light — are given as half-spaces bounding its support, and the integration stops at them
//! exactly instead of straddling them). Cells expected to receive fewer than 5 samples are
//! pooled into one cell (Pearson's rule; cells of expected count exactly 0 are left out, but may hold
//! at most N·10⁻⁵ stray samples). Pearson's χ² = Σ (O − E)²/E over the cells used has
//! dof = cells − 1; a test fails when its p-value is below 10⁻⁴. Routines that may return `None` get
//! one more cell, the failures, with expected mass 1 − ∫pdf dω. The total ∫pdf dω is also checked
//! against 1 (or against the success probability, through that cell).
//!
//! Binary choices (the dielectric's reflect/refract) are binomial z-tests against an independent
//! Fresnel formula, |z| < 5. `harness_rejects_wrong_pdfs` shows the harness can fail.
//! `cargo test --test sampling -- --nocapture` prints every statistic.

use cesta::bsdf::{Bsdf, Material, Mode, Model};
use cesta::light::{Light, Target};
use cesta::rng::Rng;
use cesta::sampling::{
    cos_hemisphere_pdf, disk_pdf, phong_lobe_pdf, sample_uniform_disk, sample_cos_hemisphere,
    sample_phong_lobe, sample_uniform_sphere, sample_uniform_triangle, uniform_sphere_pdf, Distribution1D,
};
use glam::{DVec3, Vec3A};
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::PI;

const SEED: u64 = 0x00C0_FFEE_5A3D;
/// Reject the null hypothesis below this p-value.
const P_MIN: f64 = 1e-4;
/// Pearson's rule: cells expected to hold fewer samples are pooled.
const MIN_EXPECTED: f64 = 5.0;
/// Binomial tests reject beyond this many standard deviations.
const Z_MAX: f64 = 5.0;

fn rng(domain: u64) -> Rng {
    Rng::for_item(SEED, 0, domain, 0)
}

fn v3(d: DVec3) -> Vec3A {
    d.as_vec3a()
}

fn d3(v: Vec3A) -> DVec3 {
    v.as_dvec3()
}

// ---------------------------------------------------------------------------------------------
// Pearson's χ² with pooling
// ---------------------------------------------------------------------------------------------

#[derive(Debug)]
struct Chi2 {
    chi2: f64,
    dof: usize,
    p: f64,
    /// Cells pooled into one because their expected count was below `MIN_EXPECTED`.
    pooled: usize,
    /// Samples that fell into cells of expected count 0.
    stray: u64,
    total: u64,
}

/// Pearson's χ² of `observed` against `expected` counts (pbrt-v3's pooling: sort by expected count,
/// pool from the smallest until the pool reaches `MIN_EXPECTED`; cells of expectation 0 only count
/// their stray samples).
fn pearson(observed: &[u64], expected: &[f64]) -> Chi2 {
    assert_eq!(observed.len(), expected.len());
    let total: u64 = observed.iter().sum();
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut chi2, mut cells, mut pooled, mut stray) = (0.0f64, 0usize, 0usize, 0u64);
    let (mut pool_o, mut pool_e) = (0.0f64, 0.0f64);
    for &i in &order {
        let (o, e) = (observed[i] as f64, expected[i]);
        assert!(e.is_finite() && e >= 0.0, "expected count {e} in cell {i}");
        if e == 0.0 {
            stray += observed[i];
        } else if e < MIN_EXPECTED || (pool_e > 0.0 && pool_e < MIN_EXPECTED) {
            pool_o += o;
            pool_e += e;
            pooled += 1;
        } else {
            chi2 += (o - e) * (o - e) / e;
            cells += 1;
        }
    }
    if pool_e > 0.0 {
        chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        cells += 1;
    }
    assert!(cells >= 2, "only {cells} usable cells: the test would mean nothing");
    let dof = cells - 1;
    let p = ChiSquared::new(dof as f64).unwrap().sf(chi2);
    Chi2 { chi2, dof, p, pooled, stray, total }
}

/// Fails unless the histogram fits: p ≥ `P_MIN` and (almost) nothing where nothing was expected.
fn assert_fit(name: &str, c: &Chi2) {
    println!(
        "{name:<44} χ² = {:>9.2}  dof = {:>4}  p = {:.4}  (pooled {}, stray {})",
        c.chi2, c.dof, c.p, c.pooled, c.stray
    );
    assert!(
        c.stray as f64 <= 1e-5 * c.total as f64,
        "{name}: {} samples in cells of zero expected mass",
        c.stray
    );
    assert!(c.p >= P_MIN, "{name}: χ² = {:.2} with {} dof, p = {:e} < {P_MIN}", c.chi2, c.dof, c.p);
}

// ---------------------------------------------------------------------------------------------
// Numerical integration
// ---------------------------------------------------------------------------------------------

/// Adaptive Simpson on `segments` equal pieces of [a, b], absolute tolerance `eps` overall.
fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, eps: f64, segments: usize) -> f64 {
    const DEPTH: u32 = 14;
    #[allow(clippy::too_many_arguments)]
    fn rec(f: &dyn Fn(f64) -> f64, a: f64, b: f64, fa: f64, fm: f64, fb: f64, whole: f64, eps: f64, depth: u32) -> f64 {
        let m = 0.5 * (a + b);
        let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
        let (flm, frm) = (f(lm), f(rm));
        let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
        let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
        let delta = left + right - whole;
        if depth == 0 || delta.abs() <= 15.0 * eps {
            left + right + delta / 15.0
        } else {
            rec(f, a, m, fa, flm, fm, left, 0.5 * eps, depth - 1) + rec(f, m, b, fm, frm, fb, right, 0.5 * eps, depth - 1)
        }
    }
    let h = (b - a) / segments as f64;
    let eps = eps / segments as f64;
    let mut fx0 = f(a);
    let mut sum = 0.0;
    for i in 0..segments {
        let x0 = a + i as f64 * h;
        let x1 = if i + 1 == segments { b } else { x0 + h };
        let xm = 0.5 * (x0 + x1);
        let (fm, fx1) = (f(xm), f(x1));
        let whole = (x1 - x0) / 6.0 * (fx0 + 4.0 * fm + fx1);
        sum += rec(f, x0, x1, fx0, fm, fx1, whole, eps, DEPTH);
        fx0 = fx1;
    }
    sum
}

// ---------------------------------------------------------------------------------------------
// The direction harness
// ---------------------------------------------------------------------------------------------

/// A (cos θ, φ) grid around `axis`: cos θ cells between `z_edges` (ascending, from −1 to 1), φ in
/// `n_phi` equal cells. Its cells' solid angles are Δ(cos θ)·Δφ.
struct Grid {
    axis: DVec3,
    s: DVec3,
    t: DVec3,
    z_edges: Vec<f64>,
    n_phi: usize,
}

/// Initial sub-cells per dimension of the numerical integration (then refined adaptively).
const SEGMENTS: usize = 8;

impl Grid {
    fn new(axis: DVec3, mut z_edges: Vec<f64>, n_phi: usize) -> Grid {
        let axis = axis.normalize();
        z_edges.extend([-1.0, 1.0]);
        z_edges.retain(|z| (-1.0..=1.0).contains(z));
        z_edges.sort_by(f64::total_cmp);
        z_edges.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        // An orthonormal basis of our own (f64), independent of cesta's `Frame`.
        let helper = if axis.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let s = axis.cross(helper).normalize();
        let t = axis.cross(s);
        Grid { axis, s, t, z_edges, n_phi }
    }

    /// `n_z` equal-solid-angle rings, plus any `extra` cos θ edges.
    fn uniform(axis: DVec3, n_z: usize, n_phi: usize, extra: &[f64]) -> Grid {
        let mut e: Vec<f64> = (0..=n_z).map(|i| -1.0 + 2.0 * i as f64 / n_z as f64).collect();
        e.extend_from_slice(extra);
        Grid::new(axis, e, n_phi)
    }

    fn n_z(&self) -> usize {
        self.z_edges.len() - 1
    }

    fn cells(&self) -> usize {
        self.n_z() * self.n_phi
    }

    fn cell(&self, d: DVec3) -> usize {
        let z = d.dot(self.axis).clamp(-1.0, 1.0);
        let iz = self.z_edges.partition_point(|&e| e <= z).clamp(1, self.n_z()) - 1;
        let mut phi = d.dot(self.t).atan2(d.dot(self.s));
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let ip = ((phi / (2.0 * PI) * self.n_phi as f64) as usize).min(self.n_phi - 1);
        iz * self.n_phi + ip
    }

    fn dir(&self, z: f64, phi: f64) -> DVec3 {
        let r = (1.0 - z * z).max(0.0).sqrt();
        self.s * (r * phi.cos()) + self.t * (r * phi.sin()) + self.axis * z
    }

    /// The arcs of the ring at height `z`, within φ ∈ [p0, p1], that lie in every half-space
    /// {d : d·m ≥ 0} of `support`. Ends cut by a half-space are moved `NUDGE` inward, so the integrand
    /// is never evaluated exactly on a discontinuity.
    fn arcs(&self, z: f64, p0: f64, p1: f64, support: &[DVec3]) -> Vec<(f64, f64)> {
        const NUDGE: f64 = 1e-8;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let mut set = vec![(p0, p1)];
        for m in support {
            let (ms, mt) = (m.dot(self.s), m.dot(self.t));
            // d·m = rr cos(φ − centre) + c on this ring.
            let rr = r * (ms * ms + mt * mt).sqrt();
            let c = z * m.dot(self.axis);
            let allowed: Vec<(f64, f64)> = if rr <= c.abs() {
                if c > 0.0 { vec![(p0, p1)] } else { Vec::new() }
            } else {
                let w = (-c / rr).acos() - NUDGE;
                let centre = mt.atan2(ms);
                (-1..=1)
                    .map(|k| (centre + 2.0 * PI * k as f64 - w, centre + 2.0 * PI * k as f64 + w))
                    .map(|(lo, hi)| (lo.max(p0), hi.min(p1)))
                    .filter(|(lo, hi)| hi > lo)
                    .collect()
            };
            let mut next = Vec::new();
            for &(a0, a1) in &set {
                for &(b0, b1) in &allowed {
                    let (lo, hi) = (a0.max(b0), a1.min(b1));
                    if hi > lo {
                        next.push((lo, hi));
                    }
                }
            }
            set = next;
        }
        set
    }

    /// Heights where the support's arcs appear, vanish or meet: the integrand of the outer (cos θ)
    /// integral has kinks there, so the integration splits at them.
    fn breaks(&self, support: &[DVec3]) -> Vec<f64> {
        let mut b = Vec::new();
        for (i, m) in support.iter().enumerate() {
            let perp = (1.0 - m.dot(self.axis).powi(2)).max(0.0).sqrt();
            b.extend([perp, -perp]);
            for m2 in &support[i + 1..] {
                let v = m.cross(*m2);
                if v.length() > 1e-12 {
                    let z = v.normalize().dot(self.axis);
                    b.extend([z, -z]);
                }
            }
        }
        b
    }

    /// ∫ pdf dω over every cell, for a `pdf` that is smooth inside its `support` (an intersection of
    /// half-spaces {d·m ≥ 0}; empty: the whole sphere) and zero outside it. Nested adaptive Simpson,
    /// cos θ outside, φ inside, each started on `SEGMENTS` pieces.
    fn integrate(&self, pdf: &dyn Fn(DVec3) -> f64, support: &[DVec3]) -> Vec<f64> {
        const EPS: f64 = 1e-8; // per cell, in probability: 0.01 samples in a million
        let dphi = 2.0 * PI / self.n_phi as f64;
        let breaks = self.breaks(support);
        let mut out = Vec::with_capacity(self.cells());
        for iz in 0..self.n_z() {
            let (z0, z1) = (self.z_edges[iz], self.z_edges[iz + 1]);
            let mut pieces = vec![z0, z1];
            pieces.extend(breaks.iter().copied().filter(|&z| z > z0 && z < z1));
            pieces.sort_by(f64::total_cmp);
            let eps_inner = 0.25 * EPS / (z1 - z0);
            for ip in 0..self.n_phi {
                let (p0, p1) = (ip as f64 * dphi, (ip + 1) as f64 * dphi);
                let inner = |z: f64| -> f64 {
                    self.arcs(z, p0, p1, support)
                        .into_iter()
                        .map(|(a, b)| {
                            let eps = eps_inner * (b - a) / (p1 - p0);
                            simpson(&|phi: f64| pdf(self.dir(z, phi)), a, b, eps, SEGMENTS)
                        })
                        .sum()
                };
                let mass = pieces
                    .windows(2)
                    .map(|w| simpson(&inner, w[0], w[1], EPS * (w[1] - w[0]) / (z1 - z0), SEGMENTS))
                    .sum();
                out.push(mass);
            }
        }
        out
    }
}

/// The cells that contribute most to χ², for the failure message.
fn worst_cells(grid: &Grid, observed: &[u64], expected: &[f64]) -> String {
    let mut v: Vec<(f64, usize)> = (0..expected.len())
        .map(|i| {
            let (o, e) = (observed[i] as f64, expected[i]);
            (if e > 0.0 { (o - e) * (o - e) / e } else if o > 0.0 { f64::INFINITY } else { 0.0 }, i)
        })
        .collect();
    v.sort_by(|a, b| b.0.total_cmp(&a.0));
    v.iter()
        .take(8)
        .map(|&(c, i)| {
            let cell = if i == grid.cells() {
                "failures".to_string()
            } else {
                let (iz, ip) = (i / grid.n_phi, i % grid.n_phi);
                format!("cos θ ∈ [{:.4}, {:.4}], φ cell {ip}", grid.z_edges[iz], grid.z_edges[iz + 1])
            };
            format!("\n  {cell}: observed {} expected {:.1} (χ² term {c:.1})", observed[i], expected[i])
        })
        .collect()
}

#[derive(Debug)]
struct DirReport {
    /// ∫ pdf dω over the whole sphere.
    mass: f64,
    /// Samples that returned `None`.
    failures: u64,
}

/// Draws `n` directions, bins them on `grid` and tests them against `pdf` (solid angle), which is
/// smooth inside `support` and zero outside (see [`Grid::integrate`]). Samples
/// that return `None` form a cell of their own with expected mass 1 − ∫pdf; with `may_fail` false
/// there must be none.
#[allow(clippy::too_many_arguments)]
fn chi2_directions(
    name: &str,
    n: usize,
    grid: &Grid,
    domain: u64,
    may_fail: bool,
    mut sample: impl FnMut(&mut Rng) -> Option<Vec3A>,
    pdf: impl Fn(Vec3A) -> f64,
    support: &[DVec3],
) -> DirReport {
    let mut rng = rng(domain);
    let mut observed = vec![0u64; grid.cells() + 1];
    for _ in 0..n {
        match sample(&mut rng) {
            Some(d) => {
                let d = d3(d);
                assert!(d.is_finite() && (d.length() - 1.0).abs() < 1e-4, "{name}: sampled a non-unit direction {d}");
                observed[grid.cell(d)] += 1;
            }
            None => observed[grid.cells()] += 1,
        }
    }
    let failures = observed[grid.cells()];
    assert!(may_fail || failures == 0, "{name}: {failures} samples failed");
    let masses = grid.integrate(&|d| pdf(v3(d)), support);
    let mass: f64 = masses.iter().sum();
    let mut expected: Vec<f64> = masses.iter().map(|m| m * n as f64).collect();
    expected.push(((1.0 - mass) * n as f64).max(0.0));
    let fit = pearson(&observed, &expected);
    println!("{name:<44} ∫pdf = {mass:.6}  failures {:.6}", failures as f64 / n as f64);
    if fit.p < P_MIN || fit.stray > 0 {
        println!("{name}: worst cells{}", worst_cells(grid, &observed, &expected));
    }
    assert_fit(name, &fit);
    DirReport { mass, failures }
}

/// cos θ edges that split a cos^n lobe into `k` rings of equal mass: where it needs resolution.
fn lobe_edges(exponent: f64, k: usize) -> Vec<f64> {
    (1..k).map(|j| (j as f64 / k as f64).powf(1.0 / (exponent + 1.0))).collect()
}

fn assert_mass(name: &str, mass: f64, want: f64) {
    assert!((mass - want).abs() < 1e-4, "{name}: ∫pdf dω = {mass}, want {want}");
}

/// A unit vector at `deg` degrees from `n`, tilted toward an arbitrary tangent.
fn at_angle(n: DVec3, deg: f64) -> DVec3 {
    let helper = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let t = n.cross(helper).normalize();
    let a = deg.to_radians();
    (n * a.cos() + t * a.sin()).normalize()
}

/// A shading normal that is not an axis, so the frames get exercised.
fn tilted_normal() -> DVec3 {
    DVec3::new(0.3, -0.5, 0.81).normalize()
}

// ---------------------------------------------------------------------------------------------
// The harness itself
// ---------------------------------------------------------------------------------------------

/// The harness can fail: it rejects cosine samples against 1/2π, and a Phong n=10 lobe against n=11.
#[test]
fn harness_rejects_wrong_pdfs() {
    let grid = Grid::uniform(DVec3::Z, 10, 20, &[]);
    let mut rng = rng(1);
    let mut observed = vec![0u64; grid.cells()];
    for _ in 0..200_000 {
        observed[grid.cell(d3(sample_cos_hemisphere(rng.uniform2())))] += 1;
    }
    let uniform_hemisphere = |d: DVec3| if d.z > 0.0 { 0.5 / PI } else { 0.0 };
    let masses = grid.integrate(&uniform_hemisphere, &[DVec3::Z]);
    assert_mass("uniform hemisphere", masses.iter().sum(), 1.0);
    let expected: Vec<f64> = masses.iter().map(|m| m * 200_000.0).collect();
    let c = pearson(&observed, &expected);
    println!("power: cosine vs uniform hemisphere   χ² = {:.1}  dof = {}  p = {:e}", c.chi2, c.dof, c.p);
    assert!(c.p < 1e-12, "the harness accepted cosine samples as uniform: p = {}", c.p);

    let grid = Grid::uniform(DVec3::Z, 10, 20, &lobe_edges(10.0, 10));
    let mut observed = vec![0u64; grid.cells()];
    for _ in 0..200_000 {
        observed[grid.cell(d3(sample_phong_lobe(rng.uniform2(), 10.0)))] += 1;
    }
    let masses = grid.integrate(&|d| phong_lobe_pdf(d.z as f32, 11.0) as f64, &[DVec3::Z]);
    let expected: Vec<f64> = masses.iter().map(|m| m * 200_000.0).collect();
    let c = pearson(&observed, &expected);
    println!("power: Phong n=10 vs pdf of n=11      χ² = {:.1}  dof = {}  p = {:e}", c.chi2, c.dof, c.p);
    assert!(c.p < 1e-12, "the harness accepted a Phong lobe of exponent 10 as 11: p = {}", c.p);
}

/// The integrator is accurate enough: ring masses of the n = 90 Phong lobe match z₁^91 − z₀^91.
#[test]
fn harness_integrates_exactly() {
    let grid = Grid::uniform(DVec3::Z, 10, 20, &lobe_edges(90.0, 10));
    let masses = grid.integrate(&|d| phong_lobe_pdf(d.z as f32, 90.0) as f64, &[DVec3::Z]);
    for iz in 0..grid.n_z() {
        let (z0, z1) = (grid.z_edges[iz], grid.z_edges[iz + 1]);
        let ring: f64 = masses[iz * grid.n_phi..(iz + 1) * grid.n_phi].iter().sum();
        let exact = z1.max(0.0).powi(91) - z0.max(0.0).powi(91);
        assert!((ring - exact).abs() < 1e-6 + 1e-5 * exact, "ring {iz}: {ring} vs {exact}");
    }
}

// ---------------------------------------------------------------------------------------------
// Warps of src/sampling.rs
// ---------------------------------------------------------------------------------------------

/// sample_cos_hemisphere is distributed as cos_hemisphere_pdf.
#[test]
fn cos_hemisphere_matches_pdf() {
    let grid = Grid::uniform(DVec3::Z, 10, 20, &[]);
    let r = chi2_directions(
        "cos hemisphere",
        1_000_000,
        &grid,
        2,
        false,
        |rng| Some(sample_cos_hemisphere(rng.uniform2())),
        |d| cos_hemisphere_pdf(d.z) as f64,
        &[DVec3::Z],
    );
    assert_mass("cos hemisphere", r.mass, 1.0);
}

/// sample_uniform_sphere is distributed as uniform_sphere_pdf.
#[test]
fn uniform_sphere_matches_pdf() {
    let grid = Grid::uniform(DVec3::new(0.2, 0.7, -0.4), 10, 20, &[]);
    let r = chi2_directions(
        "uniform sphere",
        1_000_000,
        &grid,
        3,
        false,
        |rng| Some(sample_uniform_sphere(rng.uniform2())),
        |_| uniform_sphere_pdf() as f64,
        &[],
    );
    assert_mass("uniform sphere", r.mass, 1.0);
}

fn phong_lobe_test(exponent: f32, domain: u64) {
    let name = format!("Phong lobe n={exponent}");
    let grid = Grid::uniform(DVec3::Z, 10, 20, &lobe_edges(exponent as f64, 10));
    let r = chi2_directions(
        &name,
        1_000_000,
        &grid,
        domain,
        false,
        |rng| Some(sample_phong_lobe(rng.uniform2(), exponent)),
        |d| phong_lobe_pdf(d.z, exponent) as f64,
        &[DVec3::Z],
    );
    assert_mass(&name, r.mass, 1.0);
}

/// sample_phong_lobe(n = 1) is distributed as phong_lobe_pdf.
#[test]
fn phong_lobe_exponent_1_matches_pdf() {
    phong_lobe_test(1.0, 4);
}

/// sample_phong_lobe(n = 10) is distributed as phong_lobe_pdf.
#[test]
fn phong_lobe_exponent_10_matches_pdf() {
    phong_lobe_test(10.0, 5);
}

/// sample_phong_lobe(n = 90) is distributed as phong_lobe_pdf.
#[test]
fn phong_lobe_exponent_90_matches_pdf() {
    phong_lobe_test(90.0, 6);
}

/// sample_uniform_disk is uniform over the unit disk's area (disk_pdf), on equal-area (r², φ) cells.
#[test]
fn uniform_disk_is_uniform_in_area() {
    let (n_r, n_phi, n) = (10usize, 20usize, 1_000_000usize);
    let mut rng = rng(7);
    let mut observed = vec![0u64; n_r * n_phi];
    for _ in 0..n {
        let p = sample_uniform_disk(rng.uniform2()).as_dvec2();
        let r2 = p.length_squared();
        assert!(r2 <= 1.0 + 1e-6, "point {p} outside the unit disk");
        let mut phi = p.y.atan2(p.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let ir = ((r2 * n_r as f64) as usize).min(n_r - 1);
        let ip = ((phi / (2.0 * PI) * n_phi as f64) as usize).min(n_phi - 1);
        observed[ir * n_phi + ip] += 1;
    }
    // dA = r dr dφ = ½ d(r²) dφ, and disk_pdf is constant: the midpoint rule is exact on each cell.
    let cell_area = 0.5 * (1.0 / n_r as f64) * (2.0 * PI / n_phi as f64);
    let pdf = disk_pdf(1.0) as f64;
    let expected = vec![pdf * cell_area * n as f64; n_r * n_phi];
    assert!((pdf * PI - 1.0).abs() < 1e-6, "disk_pdf(1) = {pdf} does not integrate to 1");
    assert_fit("uniform disk", &pearson(&observed, &expected));
}

/// sample_uniform_triangle is uniform in area: equal counts in barycentric cells, by their area inside.
#[test]
fn uniform_triangle_is_uniform_in_area() {
    let (k, n) = (20usize, 1_000_000usize);
    let mut rng = rng(8);
    let mut observed = vec![0u64; k * k];
    for _ in 0..n {
        let b = sample_uniform_triangle(rng.uniform2()).as_dvec2();
        assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6, "barycentrics {b} outside the triangle");
        let i = ((b.x * k as f64) as usize).min(k - 1);
        let j = ((b.y * k as f64) as usize).min(k - 1);
        observed[i * k + j] += 1;
    }
    // Area density 1/area; the reference triangle has area ½, a grid cell 1/k², the diagonal cuts its
    // cells through two corners.
    let pdf = 2.0;
    let cell = 1.0 / (k * k) as f64;
    let expected: Vec<f64> = (0..k * k)
        .map(|c| {
            let (i, j) = (c / k, c % k);
            let inside = match (i + j + 1).cmp(&k) {
                std::cmp::Ordering::Less => cell,
                std::cmp::Ordering::Equal => 0.5 * cell,
                std::cmp::Ordering::Greater => 0.0,
            };
            pdf * inside * n as f64
        })
        .collect();
    assert!((expected.iter().sum::<f64>() - n as f64).abs() < 1e-6 * n as f64);
    assert_fit("uniform triangle", &pearson(&observed, &expected));
}

/// Distribution1D draws index i with probability w_i/Σw (discrete χ²) and never a zero-weight index.
#[test]
fn distribution_1d_matches_weights() {
    let weights = [0.0f32, 2.0, 0.0, 0.0, 5.0, 1.0, 0.25, 0.0, 3.0, 8.0, 0.5, 0.0];
    let total: f64 = weights.iter().map(|&w| w as f64).sum();
    let dist = Distribution1D::new(&weights);
    assert!(!dist.is_empty());
    for (i, &w) in weights.iter().enumerate() {
        assert!((dist.pmf(i) as f64 - w as f64 / total).abs() < 1e-6, "pmf({i}) = {}", dist.pmf(i));
    }
    let n = 1_000_000usize;
    let mut rng = rng(9);
    let mut observed = vec![0u64; weights.len()];
    for _ in 0..n {
        let (i, pmf) = dist.sample(rng.uniform());
        assert!(i < weights.len());
        assert_eq!(pmf, dist.pmf(i), "sample returned a pmf other than pmf({i})");
        observed[i] += 1;
    }
    for (i, &w) in weights.iter().enumerate() {
        if w == 0.0 {
            assert_eq!(observed[i], 0, "zero-weight index {i} drawn {} times", observed[i]);
        }
    }
    // Adversarial u: 0, the largest u < 1, and every CDF step and its neighbouring floats.
    let mut us = vec![0.0f32, 1.0 - f32::EPSILON / 2.0];
    let mut acc = 0.0f64;
    for &w in &weights {
        acc += w as f64 / total;
        let c = acc as f32;
        us.extend([c, f32::from_bits(c.to_bits().saturating_sub(1)), f32::from_bits(c.to_bits() + 1)]);
    }
    for u in us.into_iter().filter(|u| (0.0..1.0).contains(u)) {
        let (i, pmf) = dist.sample(u);
        assert!(weights[i] > 0.0 && pmf > 0.0, "u = {u:e} drew zero-weight index {i}");
    }
    let expected: Vec<f64> = weights.iter().map(|&w| w as f64 / total * n as f64).collect();
    assert_fit("Distribution1D", &pearson(&observed, &expected));
}

// ---------------------------------------------------------------------------------------------
// BSDFs: sample() against eval().pdf_w
// ---------------------------------------------------------------------------------------------

fn material(model: Model) -> Material {
    Material { name: "test".into(), model, two_sided: false }
}

/// The Diffuse BSDF's sampled directions are distributed as eval().pdf_w, which sample() reports.
#[test]
fn diffuse_bsdf_sample_matches_eval_pdf() {
    let n = tilted_normal();
    let m = material(Model::Diffuse { albedo: Vec3A::splat(0.8) });
    let wo = at_angle(n, 35.0);
    let bsdf = Bsdf::new(&m, v3(n), v3(n), v3(wo)).expect("front side");
    let grid = Grid::uniform(n, 10, 20, &[]);
    let r = chi2_directions(
        "diffuse BSDF",
        1_000_000,
        &grid,
        10,
        true,
        |rng| {
            let (uc, u) = (rng.uniform(), rng.uniform2());
            bsdf.sample(uc, u, Mode::Radiance).map(|s| {
                let e = bsdf.eval(s.wi, Mode::Radiance);
                assert!((s.pdf_w - e.pdf_w).abs() <= 1e-4 * e.pdf_w, "sample pdf {} vs eval pdf {}", s.pdf_w, e.pdf_w);
                assert!(!s.delta);
                s.wi
            })
        },
        |d| bsdf.eval(d, Mode::Radiance).pdf_w as f64,
        &[n],
    );
    assert_mass("diffuse BSDF", r.mass, 1.0);
    assert!(r.failures <= 10, "{} diffuse samples failed", r.failures);
}

/// With a shading normal 25° off the geometric one, Diffuse sampling fails exactly where eval().pdf_w is 0.
#[test]
fn diffuse_bsdf_shading_normal_matches_eval_pdf() {
    let ng = tilted_normal();
    let ns = at_angle(ng, 25.0);
    let m = material(Model::Diffuse { albedo: Vec3A::splat(0.8) });
    let wo = at_angle(ng, -30.0);
    assert!(wo.dot(ng) > 0.0 && wo.dot(ns) > 0.0);
    let bsdf = Bsdf::new(&m, v3(ng), v3(ns), v3(wo)).expect("front side");
    let grid = Grid::uniform(ns, 10, 20, &[]);
    let r = chi2_directions(
        "diffuse BSDF, shading normal",
        1_000_000,
        &grid,
        14,
        true,
        |rng| {
            let (uc, u) = (rng.uniform(), rng.uniform2());
            bsdf.sample(uc, u, Mode::Radiance).map(|s| s.wi)
        },
        |d| bsdf.eval(d, Mode::Radiance).pdf_w as f64,
        &[ng, ns],
    );
    // The cosine lobe about ns loses (1 − cos 25°)/2 of its mass behind the geometric surface.
    let lost = (1.0 - 25f64.to_radians().cos()) / 2.0;
    assert!((1.0 - r.mass - lost).abs() < 1e-4, "∫pdf = {}, want {}", r.mass, 1.0 - lost);
}

/// The Phong BSDF (kd 0.1, ks 0.7, n 90, like the reference floor) with `wo` at `theta_o` degrees.
fn phong_bsdf_test(theta_o: f64, domain: u64) -> DirReport {
    let name = format!("Phong BSDF, wo at {theta_o}°");
    let n = tilted_normal();
    let exponent = 90.0f32;
    let m = material(Model::Phong { diffuse: Vec3A::splat(0.1), specular: Vec3A::splat(0.7), exponent });
    let wo = at_angle(n, theta_o);
    let bsdf = Bsdf::new(&m, v3(n), v3(n), v3(wo)).expect("front side");
    let mirror = 2.0 * wo.dot(n) * n - wo;
    // Rings of equal solid angle about the mirror direction, plus rings of equal lobe mass where it is narrow.
    let grid = Grid::uniform(mirror, 10, 24, &lobe_edges(exponent as f64, 12));
    let r = chi2_directions(
        &name,
        1_000_000,
        &grid,
        domain,
        true,
        |rng| {
            let (uc, u) = (rng.uniform(), rng.uniform2());
            bsdf.sample(uc, u, Mode::Radiance).map(|s| {
                assert!(s.pdf_w > 0.0 && !s.delta);
                s.wi
            })
        },
        |d| bsdf.eval(d, Mode::Radiance).pdf_w as f64,
        &[n],
    );
    assert!(r.mass <= 1.0 + 1e-4, "{name}: ∫pdf dω = {} > 1", r.mass);
    r
}

/// Phong BSDF sampling at normal incidence matches eval().pdf_w, and (almost) never fails.
#[test]
fn phong_bsdf_normal_incidence_matches_eval_pdf() {
    let r = phong_bsdf_test(0.0, 11);
    assert_mass("Phong BSDF 0°", r.mass, 1.0);
    assert!(r.failures <= 10, "{} samples failed at normal incidence", r.failures);
}

/// Phong BSDF sampling with wo at 45° matches eval().pdf_w; failures match the lobe's mass below the horizon.
#[test]
fn phong_bsdf_45_degrees_matches_eval_pdf() {
    phong_bsdf_test(45.0, 12);
}

/// Phong BSDF sampling at grazing wo (80°) matches eval().pdf_w; failures match the lobe's mass below the horizon.
#[test]
fn phong_bsdf_grazing_matches_eval_pdf() {
    let r = phong_bsdf_test(80.0, 13);
    assert!(r.failures > 0, "a grazing lobe must lose samples under the horizon");
}

/// Reference unpolarised Fresnel reflectance (Hecht, Optics §4.6), in f64: light arriving in a medium
/// of index `n_i` at `cos_i` onto one of index `n_t`.
fn fresnel_reference(cos_i: f64, n_i: f64, n_t: f64) -> f64 {
    let sin_t = n_i / n_t * (1.0 - cos_i * cos_i).max(0.0).sqrt();
    if sin_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t * sin_t).sqrt();
    let rs = (n_i * cos_i - n_t * cos_t) / (n_i * cos_i + n_t * cos_t);
    let rp = (n_t * cos_i - n_i * cos_t) / (n_t * cos_i + n_i * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// Samples the dielectric (IOR 1.6 in air) with wo at `theta` degrees in front of the normal (`inside`
/// false) or behind it; returns (reflections, refractions, z of the reflection count against Fresnel).
fn dielectric_test(theta: f64, inside: bool, domain: u64) -> (u64, u64, f64) {
    let (ior, ior_out) = (1.6f64, 1.0f64);
    let m = material(Model::Dielectric { ior: ior as f32, ior_outside: ior_out as f32 });
    let ng = tilted_normal();
    let side = if inside { -ng } else { ng };
    let wo = at_angle(side, theta);
    let (n_i, n_t) = if inside { (ior, ior_out) } else { (ior_out, ior) };
    let f = fresnel_reference(theta.to_radians().cos(), n_i, n_t);
    let bsdf = Bsdf::new(&m, v3(ng), v3(ng), v3(wo)).expect("dielectrics are two-sided");
    let n = 200_000u64;
    let mut rng = rng(domain);
    let (mut refl, mut refr) = (0u64, 0u64);
    for _ in 0..n {
        let (uc, u) = (rng.uniform(), rng.uniform2());
        let s = bsdf
            .sample(uc, u, Mode::Radiance)
            .unwrap_or_else(|| panic!("dielectric sample failed at {theta}° (inside: {inside})"));
        assert!(s.delta);
        let wi = d3(s.wi);
        if wi.dot(side) > 0.0 {
            refl += 1;
            let mirror = 2.0 * wo.dot(side) * side - wo;
            assert!((wi - mirror).length() < 1e-4, "reflection {wi} is not the mirror direction {mirror}");
            assert!((s.pdf_w as f64 - f).abs() < 1e-5, "reflection pdf {} vs Fresnel {f}", s.pdf_w);
        } else {
            refr += 1;
            let sin_i = wo.cross(side).length();
            let sin_t = wi.cross(side).length();
            assert!((n_i * sin_i - n_t * sin_t).abs() < 1e-4, "refraction breaks Snell's law: {sin_i} vs {sin_t}");
            assert!((s.pdf_w as f64 - (1.0 - f)).abs() < 1e-5, "refraction pdf {} vs 1 − Fresnel {}", s.pdf_w, 1.0 - f);
        }
    }
    let sd = (n as f64 * f * (1.0 - f)).sqrt();
    let z = if sd > 0.0 { (refl as f64 - n as f64 * f) / sd } else { 0.0 };
    println!(
        "dielectric {:>7} θ = {theta:>4}°  F = {f:.6}  reflected {:.6}  z = {z:+.3}",
        if inside { "inside" } else { "outside" },
        refl as f64 / n as f64
    );
    (refl, refr, z)
}

/// The dielectric reflects with the Fresnel probability, from outside and inside, at several angles.
#[test]
fn dielectric_chooses_reflection_with_fresnel_probability() {
    let mut domain = 20;
    for (theta, inside) in [
        (0.0, false),
        (30.0, false),
        (60.0, false),
        (75.0, false),
        (85.0, false),
        (0.0, true),
        (20.0, true),
        (35.0, true),
    ] {
        domain += 1;
        let (refl, refr, z) = dielectric_test(theta, inside, domain);
        assert!(refl > 0 && refr > 0);
        assert!(z.abs() < Z_MAX, "θ = {theta}°, inside {inside}: reflection frequency off by z = {z}");
    }
}

/// Beyond the critical angle (asin(1/1.6) ≈ 38.7°) the dielectric always reflects from inside.
#[test]
fn dielectric_total_internal_reflection() {
    let critical = (1.0f64 / 1.6).asin().to_degrees();
    let mut domain = 40;
    for theta in [40.0, 50.0, 65.0, 85.0] {
        assert!(theta > critical);
        domain += 1;
        let (refl, refr, _) = dielectric_test(theta, true, domain);
        assert_eq!(refr, 0, "θ = {theta}° beyond the critical angle {critical:.2}°: {refr} refractions");
        assert_eq!(refl, 200_000);
    }
}

// ---------------------------------------------------------------------------------------------
// Lights: sample_li against pdf_li, sample_le's direction against its pdf_w
// ---------------------------------------------------------------------------------------------

/// A triangle light with n = normalise((p1 − p0) × (p2 − p0)) and area = half that cross product's length.
fn triangle_light(p: [Vec3A; 3]) -> Light {
    let c = (p[1] - p[0]).cross(p[2] - p[0]);
    Light::Triangle { prim: 0, p, n: c.normalize(), area: 0.5 * c.length(), radiance: Vec3A::ONE }
}

/// Where the ray from `o` along `d` meets the plane through `p0` with normal `n` (in front of `o`).
fn hit_plane(o: DVec3, d: DVec3, p0: DVec3, n: DVec3) -> Option<DVec3> {
    let t = (p0 - o).dot(n) / d.dot(n);
    (t > 0.0 && t.is_finite()).then(|| o + d * t)
}

/// The spherical triangle the triangle `p` subtends from `x`, as three half-spaces {d·m ≥ 0}.
fn subtended(x: DVec3, p: [DVec3; 3]) -> [DVec3; 3] {
    let v = p.map(|q| q - x);
    std::array::from_fn(|i| {
        let m = v[i].cross(v[(i + 1) % 3]).normalize();
        if m.dot(v[(i + 2) % 3]) < 0.0 { -m } else { m }
    })
}

fn triangle_light_test(name: &str, p: [Vec3A; 3], x: Vec3A, domain: u64) {
    let light = triangle_light(p);
    let Light::Triangle { n, .. } = light else { unreachable!() };
    let pd = p.map(d3);
    let xd = d3(x);
    assert!(n.dot(x - p[0]) > 0.0, "{name}: the receiver must see the light's front");
    // Bin around the direction of the centroid, with rings only over the cone that holds the triangle.
    let axis = ((pd[0] + pd[1] + pd[2]) / 3.0 - xd).normalize();
    let z_min = pd.iter().map(|&q| (q - xd).normalize().dot(axis)).fold(1.0, f64::min);
    assert!(z_min > 0.05, "{name}: the triangle must fit in a cone around the axis");
    let z_lo = z_min - 0.02 * (1.0 - z_min);
    let edges: Vec<f64> = (0..=12).map(|i| z_lo + (1.0 - z_lo) * i as f64 / 12.0).collect();
    let grid = Grid::new(axis, edges, 24);
    let nd = d3(n);
    let r = chi2_directions(
        name,
        1_000_000,
        &grid,
        domain,
        false,
        |rng| {
            let s = light.sample_li(x, rng.uniform2())?;
            let Target::Surface { p: q, n: nq, .. } = s.target else { panic!("area light without a surface target") };
            let pdf = light.pdf_li(x, q, nq);
            assert!((s.pdf_w - pdf).abs() <= 1e-3 * pdf, "sample_li pdf {} vs pdf_li {pdf}", s.pdf_w);
            Some(s.wi)
        },
        // Inside the subtended triangle (the support), the pdf of the point the ray finds on the light.
        |d| match hit_plane(xd, d3(d).normalize(), pd[0], nd) {
            Some(q) => light.pdf_li(x, v3(q), n) as f64,
            None => 0.0,
        },
        &subtended(xd, pd),
    );
    assert_mass(name, r.mass, 1.0);
}

/// Triangle-light sample_li from a point facing it: directions distributed as pdf_li.
#[test]
fn triangle_light_sample_li_matches_pdf_li() {
    let p = [Vec3A::new(-0.6, -0.4, 1.5), Vec3A::new(0.1, 0.8, 1.8), Vec3A::new(0.9, -0.2, 1.2)];
    triangle_light_test("triangle light sample_li", p, Vec3A::new(0.05, -0.1, 0.0), 50);
}

/// Triangle-light sample_li from a point close to the light and seeing it obliquely (strongly varying pdf).
#[test]
fn triangle_light_sample_li_oblique_close() {
    let p = [Vec3A::new(0.0, 0.0, 0.0), Vec3A::new(2.0, 0.0, 0.0), Vec3A::new(0.0, 2.0, 0.0)];
    // n = +z; the receiver is just above the plane, outside the triangle near its hypotenuse.
    triangle_light_test("triangle light sample_li, oblique", p, Vec3A::new(1.6, 1.4, 0.35), 51);
}

/// The background's sample_li is uniform over the sphere: pdf_li = 1/4π, also reported as pdf_w.
#[test]
fn background_sample_li_matches_pdf_li() {
    let light = Light::Background { radiance: Vec3A::splat(0.5) };
    let x = Vec3A::new(1.0, -2.0, 0.5);
    let grid = Grid::uniform(DVec3::new(-0.3, 0.2, 0.9), 10, 20, &[]);
    let r = chi2_directions(
        "background sample_li",
        1_000_000,
        &grid,
        52,
        false,
        |rng| {
            let s = light.sample_li(x, rng.uniform2())?;
            assert!((s.pdf_w - light.pdf_li(x, Vec3A::ZERO, Vec3A::Z)).abs() < 1e-7);
            Some(s.wi)
        },
        |d| light.pdf_li(x, x + d, -d) as f64,
        &[],
    );
    assert_mass("background", r.mass, 1.0);
    assert!(((light.pdf_li(x, x, Vec3A::Z) as f64) - 0.25 / PI).abs() < 1e-7);
}

/// A triangle light's sample_le emits directions distributed as its pdf_w (cosine about the normal).
#[test]
fn triangle_light_sample_le_directions_match_pdf() {
    let p = [Vec3A::new(-0.6, -0.4, 1.5), Vec3A::new(0.1, 0.8, 1.8), Vec3A::new(0.9, -0.2, 1.2)];
    let light = triangle_light(p);
    let Light::Triangle { n, area, .. } = light else { unreachable!() };
    let grid = Grid::uniform(d3(n), 10, 20, &[]);
    let r = chi2_directions(
        "triangle light sample_le direction",
        1_000_000,
        &grid,
        53,
        true,
        |rng| {
            let e = light.sample_le(rng.uniform2(), rng.uniform2(), Vec3A::ZERO, 10.0)?;
            let cos = e.dir.dot(n);
            assert!((e.pdf_w - cos_hemisphere_pdf(cos)).abs() <= 1e-4 * e.pdf_w.max(1e-3));
            assert!((e.pdf_a - 1.0 / area).abs() <= 1e-5 / area);
            assert!((e.origin - p[0]).dot(n).abs() < 1e-5, "origin off the triangle's plane");
            Some(e.dir)
        },
        |d| cos_hemisphere_pdf(d.dot(n)) as f64,
        &[d3(n)],
    );
    assert_mass("sample_le", r.mass, 1.0);
    assert!(r.failures <= 10);
}
