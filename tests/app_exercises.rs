//! The exercises and their grader (issue 19), tested: the committed stubs and expected values are
//! the reference's; the reference passes every exercise under several seeds; known-wrong variants
//! fail, each with its hint; correct variants written differently pass; the stochastic check's
//! false-rejection rate is measured on the reference; a hand-out keeps no solution.

// `!(x > 0.0)` on purpose, as in the renderer: true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use cesta::app::exercises::{grade_with, Case, Exercise, Status, EXERCISES, FALSE_REJECTION};

fn exercise(id: &str) -> &'static Exercise {
    EXERCISES.iter().find(|e| e.id == id).unwrap_or_else(|| panic!("no exercise {id}"))
}

fn quiet<T>(f: impl FnOnce() -> T) -> T {
    cesta::app::exercises::with_quiet_panics(f)
}

/// The exercises' switches and the panic hook are the process's: the tests here take turns.
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn turn() -> std::sync::MutexGuard<'static, ()> {
    TURN.lock().unwrap_or_else(|e| e.into_inner())
}

/// The expected values are the reference's outputs on the inputs made from the real scenes:
/// insta snapshots in `exercises/expected/`, which the grader reads.
#[test]
fn expected_values_are_the_references() {
    let _turn = turn();
    assert!(EXERCISES.len() >= 20);
    for e in &EXERCISES {
        let inputs = (e.generate)();
        assert!(inputs.len() >= 5, "{}: only {} inputs", e.id, inputs.len());
        let cases: Vec<Case> = inputs
            .into_iter()
            .map(|input| {
                let expected = match e.check {
                    // A random choice: the probabilities of the outcomes, normalised.
                    cesta::app::exercises::Check::Frequencies { .. } => {
                        let total: f64 = input.iter().sum();
                        input.iter().map(|p| p / total).collect()
                    }
                    // A random decision: the reference's outputs integrated over u.
                    cesta::app::exercises::Check::Means { .. } => cesta::app::exercises::expected_means(&e.reference, &input),
                    cesta::app::exercises::Check::Cases { .. } => (e.reference)(&input),
                };
                Case { input, expected }
            })
            .collect();
        insta::with_settings!({ snapshot_path => "../exercises/expected", omit_expression => true }, {
            insta::assert_snapshot!(e.id, e.snapshot_text(&cases));
        });
    }
}

/// The reference images of the exercises' pictures are the reference's renders, bit for bit
/// (`CESTA_UPDATE_EXPECTED=1` writes them anew).
#[test]
fn reference_pictures_are_the_references() {
    let _turn = turn();
    for e in &EXERCISES {
        let img = cesta::app::exercises::reference_picture(e).unwrap();
        let path = cesta::app::exercises::picture_reference_path(e);
        if std::env::var_os("CESTA_UPDATE_EXPECTED").is_some() {
            img.save(&path).unwrap();
        }
        assert!(path.exists(), "{}: the reference picture {} is missing (CESTA_UPDATE_EXPECTED=1 writes it)", e.id, path.display());
        let committed = cesta::film::Image::load(&path).unwrap();
        assert_eq!(committed.pixels, img.pixels, "{}: the committed picture is not the reference's render", e.id);
    }
}

/// A picture of a stub says that the student's function panicked; the grader goes on.
#[test]
fn a_picture_of_a_stub_reports_the_panic() {
    let _turn = turn();
    let e = exercise("ch08-ppm-update");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("exercise-pictures");
    // The student's function is the stub here: the picture must report the panic, not crash.
    let err = quiet(|| cesta::app::exercises::picture(e, &dir.join("x.png"))).unwrap_err();
    assert!(err.contains("panicked"), "{err}");
    let err = quiet(|| cesta::app::exercises::diagram(exercise("ch04-choose-light"), &dir.join("y.png"))).unwrap_err();
    assert!(err.contains("panicked"), "{err}");
    // Chapter 7's exercises have no diagram.
    assert_eq!(quiet(|| cesta::app::exercises::diagram(exercise("ch07-final-gather"), &dir.join("z.png"))), Ok(None));
}

#[test]
fn stubs_are_the_committed_files_and_grade_as_not_started() {
    let _turn = turn();
    for e in &EXERCISES {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(e.file);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|x| panic!("{}: {x}", path.display()));
        assert_eq!(text, e.stub(), "{}: the committed exercise file is not its stub (`cesta exercises reset --all`)", e.file);
        assert!(matches!(quiet(|| grade_with(e, &e.student, 1)), Status::NotStarted), "{}: the stub must grade as not started", e.id);
        assert!(!e.hints.is_empty() && !e.formula.is_empty() && !e.mistakes.is_empty(), "{}", e.id);
    }
}

/// The reference passes every exercise under several seeds. (For a stochastic check each seed can
/// reject a correct solution at the stated rate, 10⁻³; the next test measures that rate.)
#[test]
fn the_reference_passes_every_exercise_under_several_seeds() {
    let _turn = turn();
    for e in &EXERCISES {
        for seed in [1, 2, 3] {
            match quiet(|| grade_with(e, &e.reference, seed)) {
                Status::Passing(_) => {}
                s => panic!("{} (seed {seed}): the reference does not pass: {s:?}", e.id),
            }
        }
    }
}

/// The false-rejection rate of the stochastic checks, measured: each stochastic exercise's
/// reference graded under 400 seeds. At the stated rate of 10⁻³ about 0.4 rejections are expected;
/// more than 4 would mean a rate above 1 %.
#[test]
fn the_stochastic_checks_reject_the_reference_at_their_stated_rate() {
    let _turn = turn();
    let stochastic: Vec<_> = EXERCISES.iter().filter(|e| !matches!(e.check, cesta::app::exercises::Check::Cases { .. })).collect();
    assert!(stochastic.len() >= 2);
    for e in stochastic {
        let rejected = (0..400).filter(|&seed| !matches!(quiet(|| grade_with(e, &e.reference, 1000 + seed)), Status::Passing(_))).count();
        eprintln!("{}: the reference rejected in {rejected} of 400 seeds (stated rate {FALSE_REJECTION})", e.id);
        assert!(rejected <= 4, "{}: {rejected} false rejections in 400", e.id);
    }
}

/// Roulette with survival decided by `survives(q, u)` (flat: u, flux, weight), the flux divided by q
/// (`divided`) or not.
fn roulette_variant(x: &[f64], survives: fn(f64, f64) -> bool, divided: bool) -> Vec<f64> {
    let q = x[4].max(x[5]).max(x[6]).min(1.0);
    if !(q > 0.0) || (q < 1.0 && !survives(q, x[0])) {
        return vec![0.0; 4];
    }
    let k = if divided { q } else { 1.0 };
    vec![1.0, x[1] * x[4] / k, x[2] * x[5] / k, x[3] * x[6] / k]
}

type Flat = Box<dyn Fn(&[f64]) -> Vec<f64>>;

fn h(x: f64) -> f64 {
    if x > 0.5 { 2.0 } else { 1.0 }
}

/// Wrong variants of each exercise, flat (numbers in, numbers out), with the hint each must get.
fn wrong_variants() -> Vec<(&'static str, &'static str, Flat, &'static str)> {
    vec![
        // ch01-mis-weight
        ("ch01-mis-weight", "fixed at 0.5", Box::new(|_| vec![0.5]), "fixed at 0.5"),
        ("ch01-mis-weight", "swapped", Box::new(|x| { let b = h(x[0]); vec![x[2].powf(b) / (x[1].powf(b) + x[2].powf(b))] }), "swapped"),
        ("ch01-mis-weight", "always balance", Box::new(|x| vec![x[1] / (x[1] + x[2])]), "balance heuristic"),
        ("ch01-mis-weight", "not normalised", Box::new(|x| vec![x[1] * x[1] / (x[2] * x[2]).max(1e-30)]), "summing to one"),
        // ch01-light-pdf
        ("ch01-light-pdf", "missing cos", Box::new(|x| vec![x[0] * x[1]]), "missing cosine"),
        ("ch01-light-pdf", "d not d²", Box::new(|x| vec![x[0] * x[1].sqrt() / x[2]]), "d instead of d²"),
        ("ch01-light-pdf", "inverse", Box::new(|x| vec![x[0] * x[2] / x[1]]), "wrong measure"),
        // ch02-camera-importance
        ("ch02-camera-importance", "cos²", Box::new(|x| vec![x[0] * x[0] / (x[1] * x[1])]), "cos² θ instead of cos³ θ"),
        ("ch02-camera-importance", "no d²", Box::new(|x| vec![1.0 / x[1].powi(3)]), "missing d²"),
        ("ch02-camera-importance", "solid angle", Box::new(|x| vec![x[1].powi(3) / (x[0] * x[0])]), "instead of its inverse"),
        // ch02-splat
        ("ch02-splat", "no 1/N", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[6] / (x[7] * x[7])).collect()), "1 / N"),
        ("ch02-splat", "d not d²", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[6] / (x[7] * x[8])).collect()), "d instead of d²"),
        ("ch02-splat", "no importance", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] / (x[7] * x[7] * x[8])).collect()), "importance left out"),
        // ch03-connection
        ("ch03-connection", "no 1/d²", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[6 + c] * x[10]).collect()), "missing 1 / d²"),
        ("ch03-connection", "1/d", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[6 + c] * x[10] / x[9].sqrt()).collect()), "d instead of d²"),
        ("ch03-connection", "no weight", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[6 + c] / x[9]).collect()), "MIS weight left out"),
        ("ch03-connection", "one BSDF", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[10] / x[9]).collect()), "BSDFs left out"),
        // ch03-mis-scatter
        ("ch03-mis-scatter", "d_vcm = 1/p unsquared", Box::new(|x| { let mut o = scatter_ok(x); if x[7] < 0.5 { o[0] = 1.0 / x[4]; } o }), "Mis(1/p_ω)"),
        ("ch03-mis-scatter", "overwrite first", Box::new(|x| { let mut y = x.to_vec(); if x[7] < 0.5 { y[1] = (1.0 / x[4]).powf(h(x[0])); } let mut o = scatter_ok(&y); if x[7] < 0.5 { o[0] = (1.0 / x[4]).powf(h(x[0])); } o }), "overwritten before"),
        ("ch03-mis-scatter", "no power", Box::new(|x| { let mut y = x.to_vec(); y[0] = 0.0; scatter_ok(&y) }), "heuristic's power"),
        ("ch03-mis-scatter", "delta as diffuse", Box::new(|x| { let mut y = x.to_vec(); y[7] = 0.0; scatter_ok(&y) }), "a specular vertex"),
        // ch04-choose-light
        ("ch04-choose-light", "uniform", Box::new(|x| { let n = x.len() - 1; let i = ((x[0] * n as f64) as usize).min(n - 1); vec![i as f64, 1.0 / n as f64] }), "uniform choice"),
        ("ch04-choose-light", "unnormalised", Box::new(|x| { let (i, _) = choose(x, false); vec![i as f64, x[1 + i] * 1.0e3 + 2.0] }), "not normalised"),
        ("ch04-choose-light", "by √power", Box::new(|x| { let r: Vec<f64> = x[1..].iter().map(|p| p.sqrt()).collect(); let t: f64 = x[1..].iter().sum(); let (i, _) = choose(&[&[x[0]][..], &r].concat(), false); vec![i as f64, x[1 + i] / t] }), "does not follow the probabilities"),
        // ch04-roulette
        ("ch04-roulette", "no 1/q", Box::new(|x| roulette_variant(x, |q, u| u < q, false)), "not divided by the survival probability"),
        ("ch04-roulette", "average channel", Box::new(|x| { let q = ((x[4] + x[5] + x[6]) / 3.0).min(1.0); if !(q > 0.0) || (q < 1.0 && x[0] >= q) { vec![0.0; 4] } else { vec![1.0, x[1] * x[4] / q, x[2] * x[5] / q, x[3] * x[6] / q] } }), "average channel"),
        ("ch04-roulette", "1 − q", Box::new(|x| roulette_variant(x, |q, u| u >= q, true)), "turned round"),
        ("ch04-roulette", "times q", Box::new(|x| { let q = x[4].max(x[5]).max(x[6]).min(1.0); if !(q > 0.0) || (q < 1.0 && x[0] >= q) { vec![0.0; 4] } else { vec![1.0, x[1] * x[4] * q, x[2] * x[5] * q, x[3] * x[6] * q] } }), "no known mistake"),
        // ch05-left-subtree
        ("ch05-left-subtree", "n/2", Box::new(|x| vec![(x[0] / 2.0).floor()]), "n / 2"),
        ("ch05-left-subtree", "(n-1)/2", Box::new(|x| vec![((x[0] - 1.0) / 2.0).floor().max(0.0)]), "n / 2"),
        ("ch05-left-subtree", "off by one", Box::new(|x| { let n = x[0] as usize; vec![cesta::chapters::kdtree::left_subtree_size(n) as f64 + if n > 2 && (n + 1).is_power_of_two() { 1.0 } else { 0.0 }] }), "off by one"),
        // ch05-heap-push
        ("ch05-heap-push", "min-heap", Box::new(|x| knn_wrong(x, 0)), "max-heap"),
        ("ch05-heap-push", "no replace", Box::new(|x| knn_wrong(x, 1)), "replace the farthest"),
        ("ch05-heap-push", "unbounded", Box::new(|x| knn_wrong(x, 2)), "never hold more than k"),
        // ch06-radiance-estimate
        ("ch06-radiance-estimate", "no 1/π", Box::new(|x| estimate_wrong(x, 0)), "1/π"),
        ("ch06-radiance-estimate", "r not r²", Box::new(|x| estimate_wrong(x, 1)), "r instead of r²"),
        ("ch06-radiance-estimate", "from behind", Box::new(|x| estimate_wrong(x, 2)), "from behind"),
        ("ch06-radiance-estimate", "k < 5", Box::new(|x| estimate_wrong(x, 3)), "k < 5 rule"),
        // ch06-cone-filter
        ("ch06-cone-filter", "no normalisation", Box::new(|x| vec![1.0 - x[0] / (x[2] * x[1]), 1.0]), "normalisation left out"),
        ("ch06-cone-filter", "no kf", Box::new(|x| vec![1.0 - x[0] / x[1], 1.0 - 2.0 / (3.0 * x[2])]), "k_f left out"),
        ("ch06-cone-filter", "both", Box::new(|x| vec![1.0 - x[0] / x[1], 1.0]), "normalisation left out"),
        // ch07-final-gather
        ("ch07-final-gather", "sum", Box::new(|x| x[0..3].to_vec()), "not divided by the number"),
        ("ch07-final-gather", "N²", Box::new(|x| x[0..3].iter().map(|v| v / (x[3] * x[3])).collect()), "N²"),
        ("ch07-final-gather", "N + 1", Box::new(|x| x[0..3].iter().map(|v| v / (x[3] + 1.0)).collect()), "no known mistake"),
        // ch07-precomputed
        ("ch07-precomputed", "no 1/π", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c]).collect()), "1/π"),
        ("ch07-precomputed", "π", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * std::f64::consts::PI).collect()), "no known mistake"),
        ("ch07-precomputed", "albedo only", Box::new(|x| (0..3).map(|c| x[c] / std::f64::consts::PI).collect()), "no known mistake"),
        // ch08-ppm-update
        ("ch08-ppm-update", "α on N", Box::new(|x| ppm(x, 1)), "α applied to N"),
        ("ch08-ppm-update", "radius by the ratio", Box::new(|x| ppm(x, 2)), "instead of its square"),
        ("ch08-ppm-update", "τ unscaled", Box::new(|x| ppm(x, 3)), "τ not scaled"),
        // ch08-radius-schedule
        ("ch08-radius-schedule", "on r", Box::new(|x| { let mut r = x[0].sqrt(); for k in 1..x[1] as u32 { r *= (f64::from(k) + x[2]) / (f64::from(k) + 1.0); } vec![r * r] }), "applied to r"),
        ("ch08-radius-schedule", "one too many", Box::new(|x| { let mut r2 = x[0]; for k in 1..=x[1] as u32 { r2 *= (f64::from(k) + x[2]) / (f64::from(k) + 1.0); } vec![r2] }), "one factor too many"),
        ("ch08-radius-schedule", "1/i", Box::new(|x| vec![x[0] / x[1]]), "no known mistake"),
        // ch09-merge-weight
        ("ch09-merge-weight", "no +1", Box::new(|x| { let m = |v: f64| v.powf(h(x[0])); vec![1.0 / (x[1] * x[7] + x[2] * m(x[5]) + x[3] * x[7] + x[4] * m(x[6]))] }), "own 1 missing"),
        ("ch09-merge-weight", "no power", Box::new(|x| vec![1.0 / (1.0 + x[1] * x[7] + x[2] * x[5] + x[3] * x[7] + x[4] * x[6])]), "heuristic's power"),
        ("ch09-merge-weight", "sides swapped", Box::new(|x| { let m = |v: f64| v.powf(h(x[0])); vec![1.0 / (1.0 + x[1] * x[7] + x[2] * m(x[6]) + x[3] * x[7] + x[4] * m(x[5]))] }), "swapped"),
        // ch09-merge-contribution
        ("ch09-merge-contribution", "no π", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[7] / x[6] / (x[8] * x[9])).collect()), "1/π"),
        ("ch09-merge-contribution", "r", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[7] / x[6] / (std::f64::consts::PI * x[8].sqrt() * x[9])).collect()), "r instead of r²"),
        ("ch09-merge-contribution", "no 1/cos", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[7] / (std::f64::consts::PI * x[8] * x[9])).collect()), "1/cos"),
        ("ch09-merge-contribution", "no 1/N", Box::new(|x| (0..3).map(|c| x[c] * x[3 + c] * x[7] / x[6] / (std::f64::consts::PI * x[8])).collect()), "1 / N_light"),
        // ch10-mis-constants (η_VCM off by π is the mistake the issue says no image mean shows)
        ("ch10-mis-constants", "η off by π", Box::new(|x| mis_constants(x, 1.0, false, 2.0)), "off by a factor π"),
        ("ch10-mis-constants", "vc = η", Box::new(|x| mis_constants(x, std::f64::consts::PI, true, 2.0)), "instead of Mis(1 / η_VCM)"),
        ("ch10-mis-constants", "no power", Box::new(|x| mis_constants(x, std::f64::consts::PI, false, 1.0)), "heuristic's power"),
        // ch10-connection-weight
        ("ch10-connection-weight", "BDPT's weight", Box::new(|x| connection_weight(x, false, true, true)), "vm_weight left out"),
        ("ch10-connection-weight", "no +1", Box::new(|x| connection_weight(x, true, false, true)), "own 1 missing"),
        ("ch10-connection-weight", "no power", Box::new(|x| connection_weight(x, true, true, false)), "heuristic's power"),
    ]
}

/// The reference's scatter in f64, for variants built on it.
fn scatter_ok(x: &[f64]) -> Vec<f64> {
    let p = |v: f64| v.powf(h(x[0]));
    let (d_vcm, d_vc, d_vm) = (x[1], x[2], x[3]);
    if x[7] > 0.5 {
        let f = p(x[6] / x[4]) * p(x[5]);
        vec![0.0, d_vc * f, d_vm * f]
    } else {
        let g = p(x[6] / x[4]);
        let rev = p(x[5]);
        vec![p(1.0 / x[4]), g * (d_vc * rev + d_vcm + x[8]), g * (d_vm * rev + d_vcm * x[9] + 1.0)]
    }
}

/// A choice by the running sums of `x[1..]` for u = `x[0]`; `reversed` scans from the last.
fn choose(x: &[f64], reversed: bool) -> (usize, f64) {
    let w = &x[1..];
    let total: f64 = w.iter().sum();
    let order: Vec<usize> = if reversed { (0..w.len()).rev().collect() } else { (0..w.len()).collect() };
    let mut acc = 0.0;
    for &i in &order {
        acc += w[i] / total;
        if x[0] < acc && w[i] > 0.0 {
            return (i, w[i] / total);
        }
    }
    let i = *order.iter().rev().find(|&&i| w[i] > 0.0).unwrap_or(&0);
    (i, w[i] / total)
}

fn knn_wrong(x: &[f64], kind: u32) -> Vec<f64> {
    let k = x[0] as usize;
    let mut r2 = x[1];
    let mut kept: Vec<f64> = Vec::new();
    for &d2 in &x[2..] {
        if d2 < r2 {
            match kind {
                // Keeps the farthest out: a min-heap drops the nearest when full.
                0 => {
                    kept.push(d2);
                    kept.sort_by(f64::total_cmp);
                    if kept.len() > k {
                        kept.remove(0);
                    }
                    if kept.len() == k {
                        r2 = kept[0];
                    }
                }
                // Never replaces once full.
                1 => {
                    if kept.len() < k {
                        kept.push(d2);
                    }
                    if kept.len() == k {
                        r2 = kept.iter().copied().fold(0.0, f64::max);
                    }
                }
                // Unbounded.
                _ => kept.push(d2),
            }
        }
    }
    kept.sort_by(f64::total_cmp);
    kept.push(r2);
    kept
}

fn estimate_wrong(x: &[f64], kind: u32) -> Vec<f64> {
    let n = [x[0], x[1], x[2]];
    let (r2, min, max, scale) = (x[3], x[4] as usize, x[5], x[6]);
    let photons: Vec<&[f64]> = x[11..].chunks(8).collect();
    let cone = x[10];
    if kind != 3 && (photons.len() < min || !(r2 > 0.0)) {
        return vec![0.0; 3];
    }
    let mut sum = [0.0; 3];
    for p in &photons {
        // The stored photon as the renderer decodes it.
        let ph = cesta::chapters::photons::Photon::new(glam::Vec3A::ZERO, glam::Vec3A::new(p[1] as f32, p[2] as f32, p[3] as f32), glam::Vec3A::new(p[4] as f32, p[5] as f32, p[6] as f32), p[7] as u32);
        let (from, flux) = (ph.from_direction(), ph.flux());
        if f64::from(ph.segments) > max {
            continue;
        }
        if kind != 2 && f64::from(from.x) * n[0] + f64::from(from.y) * n[1] + f64::from(from.z) * n[2] <= 0.0 {
            continue;
        }
        let w = if cone > 0.0 { 1.0 - f64::from(p[0] as f32).sqrt() / (cone * r2.sqrt()) } else { 1.0 };
        for c in 0..3 {
            sum[c] += x[7 + c] * f64::from(flux[c]) * w;
        }
    }
    let norm = if cone > 0.0 { 1.0 - 2.0 / (3.0 * cone) } else { 1.0 };
    let area = norm * match kind {
        0 => r2,
        1 => std::f64::consts::PI * r2.sqrt(),
        _ => std::f64::consts::PI * r2,
    };
    sum.iter().map(|s| s * scale / area).collect()
}

fn ppm(x: &[f64], kind: u32) -> Vec<f64> {
    let (n, r2, m, a) = (x[0], x[1], x[5], x[9]);
    if m <= 0.0 {
        return x[0..5].to_vec();
    }
    let n_new = if kind == 1 { a * n + m } else { n + a * m };
    let shrink = (n + a * m) / (n + m);
    let r2_new = if kind == 2 { r2 * shrink.sqrt() } else { r2 * shrink };
    let tau: Vec<f64> = (0..3).map(|c| if kind == 3 { x[2 + c] + x[6 + c] } else { (x[2 + c] + x[6 + c]) * shrink }).collect();
    [&[n_new, r2_new][..], &tau].concat()
}

fn mis_constants(x: &[f64], pi: f64, vc_is_eta: bool, power: f64) -> Vec<f64> {
    let beta = if x[0] > 0.5 { power } else { 1.0 };
    let eta = pi * x[1] * x[2];
    let vm = if x[3] > 0.5 { eta.powf(beta) } else { 0.0 };
    let vc = if x[3] > 0.5 && x[4] > 0.5 { if vc_is_eta { eta.powf(beta) } else { (1.0 / eta).powf(beta) } } else { 0.0 };
    vec![vm, vc]
}

fn connection_weight(x: &[f64], with_vm: bool, with_one: bool, power: bool) -> Vec<f64> {
    let m = |v: f64| if x[0] > 0.5 && power { v * v } else { v };
    let vm = if with_vm { x[11] } else { 0.0 };
    let wl = m(x[7]) * (vm + x[1] + x[2] * m(x[10]));
    let wc = m(x[9]) * (vm + x[4] + x[5] * m(x[8]));
    vec![1.0 / (wl + if with_one { 1.0 } else { 0.0 } + wc)]
}

#[test]
fn wrong_variants_fail_with_their_hints() {
    let _turn = turn();
    let variants = wrong_variants();
    for e in &EXERCISES {
        let n = variants.iter().filter(|v| v.0 == e.id).count();
        assert!(n >= 3, "{}: only {n} wrong variants tested", e.id);
    }
    let mut report = Vec::new();
    for (id, name, f, hint) in &variants {
        let e = exercise(id);
        let status = quiet(|| grade_with(e, f.as_ref(), 7));
        let Status::Failing(failures) = &status else { panic!("{id}: the wrong variant `{name}` passed: {status:?}") };
        let said: Vec<&str> = failures.iter().flat_map(|f| f.likely.iter().copied()).collect();
        if *hint == "no known mistake" {
            // A mistake the table does not list: it must still fail, and say where.
            assert!(!failures[0].input.is_empty() && !failures[0].got.is_empty(), "{id}/{name}");
        } else {
            assert!(said.iter().any(|s| s.contains(hint)), "{id}: the wrong variant `{name}` failed without the hint `{hint}`; it said {said:?}\n{}", cesta::app::exercises::report(e, &status));
        }
        report.push(format!("{id}: {name}"));
    }
    eprintln!("{} wrong variants caught, each with its hint", report.len());
}

/// Correct solutions written differently pass: another algebra, another use of the random number.
#[test]
fn correct_variants_written_differently_pass() {
    let _turn = turn();
    let variants: Vec<(&str, Flat)> = vec![
        ("ch01-mis-weight", Box::new(|x| { let r = (x[2] / x[1]).powf(h(x[0])); vec![1.0 / (1.0 + r)] })),
        ("ch04-choose-light", Box::new(|x| { let (i, p) = choose(x, true); vec![i as f64, p] })),
        ("ch04-roulette", Box::new(|x| roulette_variant(x, |q, u| u >= 1.0 - q, true))),
        ("ch08-ppm-update", Box::new(|x| { if x[5] <= 0.0 { return x[0..5].to_vec(); } let keep = x[9] * x[5]; let ratio = 1.0 - (x[5] - keep) / (x[0] + x[5]); [&[x[0] + keep, x[1] * ratio][..], &(0..3).map(|c| x[2 + c] * ratio + x[6 + c] * ratio).collect::<Vec<_>>()].concat() })),
        ("ch03-mis-scatter", Box::new(scatter_ok)),
        ("ch05-left-subtree", Box::new(|x| { let n = x[0] as usize; if n <= 1 { return vec![0.0]; } let mut full = 1; while 2 * full < n { full = 2 * full + 1; } let last = n - full; let half = full.div_ceil(2); vec![((full - 1) / 2 + last.min(half)) as f64] })),
    ];
    for (id, f) in &variants {
        let e = exercise(id);
        match quiet(|| grade_with(e, f.as_ref(), 3)) {
            Status::Passing(_) => {}
            s => panic!("{id}: a correct variant failed: {}", cesta::app::exercises::report(e, &s)),
        }
    }
}

/// Every `.rs` file under `roots`, with its text.
fn rust_files(roots: &[std::path::PathBuf]) -> Vec<(std::path::PathBuf, String)> {
    let mut files = Vec::new();
    let mut stack = roots.to_vec();
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap().flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                files.push((p, text));
            }
        }
    }
    files
}

/// Every chapter exercise's solution sits between markers the hand-out removes, with the
/// student's call just above: a hand-out keeps no solution.
#[test]
fn every_solution_is_marked_for_the_hand_out() {
    let _turn = turn();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found = std::collections::BTreeSet::new();
    for (p, text) in rust_files(&[root.join("chapters")]) {
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            if let Some(marker) = l.trim().strip_prefix("// solution ") {
                // `// solution ID: CODE` (a second copy of the formula) names its replacement.
                let (id, replaced) = marker.split_once(": ").map_or((marker, false), |(id, _)| (id, true));
                assert!(replaced || lines[i.saturating_sub(3)..i].iter().any(|a| a.contains("return crate::exercises::")), "{}:{}: no student call above the solution", p.display(), i + 1);
                assert!(lines[i..].iter().any(|a| a.trim() == "// end of solution"), "{}:{}: no end", p.display(), i + 1);
                found.insert(id.to_string());
            }
        }
    }
    let ids: std::collections::BTreeSet<String> = EXERCISES.iter().map(|e| e.id.to_string()).collect();
    assert_eq!(found, ids, "every exercise's solution is marked");
}

/// The hand-out's code (chapters and engine, as `cesta exercises export` writes them) holds no line
/// of any solution: a formula written out a second time, say in a fast path, must be marked too.
#[test]
fn the_hand_out_keeps_no_solution_line() {
    let _turn = turn();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let files = rust_files(&[root.join("chapters"), root.join("src")]);
    // The solutions' lines of code (not the short ones such as `}` or `q`).
    let mut solution_lines = std::collections::BTreeSet::new();
    for (_, text) in &files {
        let mut inside = false;
        for l in text.lines().map(str::trim) {
            if l.starts_with("// solution ") {
                inside = true;
            } else if l == "// end of solution" {
                inside = false;
            } else if inside && l.len() >= 24 && !l.starts_with("//") {
                solution_lines.insert(l.to_string());
            }
        }
    }
    // Lines that give nothing away: a sum set to zero, and the form w = 1 / (w_light + 1 + w_camera)
    // that the weights' doc comments state (the exercises are what goes into w_light and w_camera).
    for common in ["let mut sum = Vec3A::ZERO;", "1.0 / (w_light + 1.0 + w_camera)"] {
        solution_lines.remove(common);
    }
    assert!(solution_lines.len() > 30, "only {} solution lines found", solution_lines.len());
    let mut kept = Vec::new();
    for (p, text) in &files {
        let hand_out = cesta::app::exercises::hand_out_text(text).unwrap();
        kept.extend(hand_out.lines().map(str::trim).filter(|l| solution_lines.contains(*l)).map(|l| format!("{}: `{l}`", p.strip_prefix(root).unwrap().display())));
    }
    assert!(kept.is_empty(), "the hand-out keeps solution lines:\n{}", kept.join("\n"));
}
