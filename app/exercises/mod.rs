//! The exercises' grader: what each exercise asks (its stub, formula and hints), how it is checked,
//! and the mistakes a failing check most likely comes from.
//!
//! Every exercise is one function (`exercises/*.rs`), seen here through a *flat* adapter: its
//! inputs and outputs as lists of numbers, so that one grader serves all twenty.
//! - Deterministic exercises ([`Check::Cases`]) are compared case by case with the reference's
//!   outputs on fixed inputs taken from the real scenes, stored as insta snapshots in
//!   `exercises/expected/` (made by `tests/app_exercises.rs` from the chapters' own code, so the
//!   grader needs only the snapshots, not the reference code), within the tolerance the quantity
//!   needs.
//! - Stochastic exercises ([`Check::Frequencies`]) are drawn many times with the grader's own random
//!   numbers and their frequencies tested against the expected probabilities: a two-sided z-test
//!   per outcome at a false-rejection rate of 10⁻³ for the whole check (Bonferroni over the
//!   outcomes), so a correct solution that maps its random numbers differently passes.
//! - Random decisions ([`Check::Means`]) are drawn many times the same way and the mean of each
//!   output tested against its expectation under the reference (integrated over the random number
//!   when the snapshot is made): a z-test per output, Bonferroni-corrected, false-rejection rate
//!   10⁻³ for the whole check.
//!
//! A failure says what was checked, on which input, expected against got, and which known
//! mistake fits the failing cases ([`Mistake`]).

mod list;

pub use list::EXERCISES;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// An exercise's function seen as numbers in, numbers out.
pub type Flat = fn(&[f64]) -> Vec<f64>;

/// A mistake a student is known to make, and how it shows in one failing case:
/// `test(input, got, expected)`.
pub struct Mistake {
    pub hint: &'static str,
    pub test: fn(&[f64], &[f64], &[f64]) -> bool,
}

/// How an exercise is checked.
pub enum Check {
    /// Case by case against the reference's outputs, within `relative` (of the larger magnitude)
    /// plus `absolute`.
    Cases { relative: f64, absolute: f64 },
    /// A random choice among outcomes: the function gets `u` (uniform in [0, 1)) first in its input
    /// and returns (outcome, its probability). `draws` per input; the probabilities it returns are
    /// compared with the expected ones, the frequencies tested by z-tests.
    Frequencies { draws: usize },
    /// A random decision whose outputs must be right on average: the function gets `u` (uniform in
    /// [0, 1)) first in its input; the mean of each output over `draws` of the grader's own `u` is
    /// compared with its expectation under the reference (the snapshot's values, integrated over
    /// `u`) by a z-test, Bonferroni-corrected over all inputs and outputs.
    Means { draws: usize },
}

/// The points at which the reference is evaluated to integrate its outputs over `u` for a
/// [`Check::Means`] (the midpoint rule: its error, 1/[`MEAN_POINTS`] for a step in `u`, is far
/// below the test's resolution).
pub const MEAN_POINTS: usize = 100_000;

/// The expectation over `u` of `f`'s outputs at input `x` (without `u`), by the midpoint rule.
#[must_use]
pub fn expected_means(f: &dyn Fn(&[f64]) -> Vec<f64>, x: &[f64]) -> Vec<f64> {
    let mut sum: Vec<f64> = Vec::new();
    for k in 0..MEAN_POINTS {
        let u = (k as f64 + 0.5) / MEAN_POINTS as f64;
        let out = f(&[&[u][..], x].concat());
        sum.resize(out.len(), 0.0);
        for (s, o) in sum.iter_mut().zip(&out) {
            *s += o;
        }
    }
    sum.iter().map(|s| s / MEAN_POINTS as f64).collect()
}

/// One exercise.
pub struct Exercise {
    /// `chNN-name`, as the student types it.
    pub id: &'static str,
    pub chapter: u32,
    pub title: &'static str,
    /// The file the student edits.
    pub file: &'static str,
    /// What the stub file imports.
    pub uses: &'static str,
    /// The function's doc comment (without the `///`): what to compute and the formula.
    pub doc: &'static str,
    /// The function's signature, as the stub declares it.
    pub signature: &'static str,
    /// The lecture's formula, one line.
    pub formula: &'static str,
    /// Hints, given one at a time by `cesta hint`.
    pub hints: &'static [&'static str],
    /// An algorithm that uses the function, for `cesta render --algo A --student ID`, with the
    /// options it needs to use it (`pm --precompute`).
    pub algo: &'static str,
    /// What the inputs are and where they come from.
    pub inputs: &'static str,
    /// The names of the input numbers and of the outputs (for messages); a trailing `…` names the
    /// rest.
    pub input_names: &'static [&'static str],
    pub output_names: &'static [&'static str],
    pub check: Check,
    /// For weights of complementary techniques: the input of the other technique's weight of the
    /// same path (the weights of a path must sum to one, which the grader checks when a case fails).
    pub partner: Option<Flat>,
    /// The student's function, flat.
    pub student: Flat,
    /// The chapter's own function, flat (teacher side: it makes the snapshots).
    pub reference: Flat,
    /// Makes the inputs from the real scenes (teacher side).
    pub generate: fn() -> Vec<Vec<f64>>,
    pub mistakes: &'static [Mistake],
}

impl Exercise {
    /// The stub file's text: what `cesta exercises reset` writes.
    #[must_use]
    pub fn stub(&self) -> String {
        let mut s = format!("//! Exercise {} (chapter {}): {}.\n//!\n", self.id, self.chapter, self.title);
        s += &format!("//! Write the function below, then `cargo run --release -- grade {}`; `cargo run --release -- hint {}`\n", self.id, self.id);
        s += &format!("//! gives a hint, `… render SCENE --algo {} --student {}` renders with your code, and\n", self.algo, self.id);
        s += &format!("//! `… exercises reset {}` puts this stub back.\n\n", self.id);
        if !self.uses.is_empty() {
            s += self.uses;
            s += "\n\n";
        }
        for line in self.doc.lines() {
            s += if line.is_empty() { "///".to_string() } else { format!("/// {line}") }.as_str();
            s += "\n";
        }
        s += "///\n";
        s += &format!("/// The lecture's formula: {}\n", self.formula);
        s += &format!("#[allow(unused_variables)]\n{} {{\n    todo!(\"exercise {}: write this function\")\n}}\n", self.signature, self.id);
        s
    }

    /// The committed snapshot of the reference's outputs.
    #[must_use]
    pub fn snapshot_path(&self) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("exercises/expected").join(format!("app_exercises__{}.snap", self.id))
    }

    /// The cases of the committed snapshot (inputs, expected outputs).
    ///
    /// # Errors
    /// A missing or malformed snapshot.
    pub fn cases(&self) -> Result<Vec<Case>, String> {
        let path = self.snapshot_path();
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e} (the exercise's expected values)", path.display()))?;
        parse_cases(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The snapshot's text for `cases` (made by the test from the reference).
    #[must_use]
    pub fn snapshot_text(&self, cases: &[Case]) -> String {
        let mut s = format!("# {}: {} => {}\n", self.id, self.input_names.join(" "), self.output_names.join(" "));
        for c in cases {
            let f = |v: &[f64]| v.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(" ");
            s += &format!("{} => {}\n", f(&c.input), f(&c.expected));
        }
        s
    }
}

/// One input and the reference's output for it.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    pub input: Vec<f64>,
    pub expected: Vec<f64>,
}

/// The cases of a snapshot's text: an insta header (skipped), a `#` comment, then `in => out` lines.
fn parse_cases(text: &str) -> Result<Vec<Case>, String> {
    // insta's header: `---`, metadata, `---`.
    let body = match text.strip_prefix("---\n") {
        Some(rest) => rest.split_once("\n---\n").map_or(rest, |(_, b)| b),
        None => text,
    };
    let mut out = Vec::new();
    for (n, line) in body.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (a, b) = line.split_once("=>").ok_or_else(|| format!("line {}: no `=>`", n + 1))?;
        let nums = |s: &str| s.split_whitespace().map(|x| x.parse::<f64>().map_err(|e| format!("line {}: {x}: {e}", n + 1))).collect::<Result<Vec<_>, _>>();
        out.push(Case { input: nums(a)?, expected: nums(b)? });
    }
    Ok(out)
}

/// The outcome of grading one exercise.
#[derive(Debug)]
pub enum Status {
    /// The function is still the stub.
    NotStarted,
    /// What failed (the first few cases), and the likely mistakes.
    Failing(Vec<Failure>),
    /// What was checked.
    Passing(String),
}

impl Status {
    #[must_use]
    pub fn label(&self) -> &'static str {
        match self {
            Status::NotStarted => "not started",
            Status::Failing(_) => "failing",
            Status::Passing(_) => "passing",
        }
    }
}

/// One failed check.
#[derive(Debug)]
pub struct Failure {
    /// What was checked, and how many cases failed.
    pub what: String,
    /// The first failing input, named.
    pub input: String,
    pub expected: String,
    pub got: String,
    /// The known mistakes that fit most failing cases.
    pub likely: Vec<&'static str>,
}

/// Calls `f` without letting a panic escape: `Err(message)` if it panicked.
fn call(f: &dyn Fn(&[f64]) -> Vec<f64>, x: &[f64]) -> Result<Vec<f64>, String> {
    catch_unwind(AssertUnwindSafe(|| f(x))).map_err(|e| {
        e.downcast_ref::<String>().cloned().or_else(|| e.downcast_ref::<&str>().map(|s| (*s).to_string())).unwrap_or_else(|| "a panic".into())
    })
}

fn named(names: &[&str], v: &[f64]) -> String {
    let mut parts = Vec::new();
    for (i, x) in v.iter().enumerate() {
        let name = names.get(i).copied().filter(|n| *n != "…").unwrap_or("");
        parts.push(if name.is_empty() { format!("{x:.6e}") } else { format!("{name} = {x:.6e}") });
        if parts.len() == 24 && v.len() > 25 {
            parts.push(format!("… ({} numbers in all)", v.len()));
            break;
        }
    }
    parts.join(", ")
}

/// Whether `got` equals `expected` within the tolerances.
fn close(got: &[f64], expected: &[f64], relative: f64, absolute: f64) -> bool {
    got.len() == expected.len()
        && got.iter().zip(expected).all(|(g, e)| (g.is_nan() && e.is_nan()) || (g - e).abs() <= relative * g.abs().max(e.abs()) + absolute)
}

/// The mistakes that fit at least 80 % of the failing `cases` (input, got, expected).
fn likely(mistakes: &'static [Mistake], failing: &[(Vec<f64>, Vec<f64>, Vec<f64>)]) -> Vec<&'static str> {
    mistakes
        .iter()
        .filter(|m| {
            // A test that indexes past a result of the wrong length does not fit (and cannot crash the grader).
            let fits = failing.iter().filter(|(x, g, e)| catch_unwind(AssertUnwindSafe(|| (m.test)(x, g, e))).unwrap_or(false)).count();
            fits * 5 >= failing.len() * 4 && fits > 0
        })
        .map(|m| m.hint)
        .collect()
}

/// Grades exercise `e` with the implementation `f` (the student's, or a variant in the tests), and
/// `seed` for the random numbers of a stochastic check.
#[must_use]
pub fn grade_with(e: &Exercise, f: &dyn Fn(&[f64]) -> Vec<f64>, seed: u64) -> Status {
    let cases = match e.cases() {
        Ok(c) => c,
        Err(m) => return Status::Failing(vec![Failure { what: "the expected values".into(), input: m, expected: String::new(), got: String::new(), likely: Vec::new() }]),
    };
    // The stub panics with `todo!`: not started.
    if let Some(c) = cases.first() {
        let x = match e.check {
            Check::Cases { .. } => c.input.clone(),
            Check::Frequencies { .. } | Check::Means { .. } => [&[0.5][..], &c.input].concat(),
        };
        if let Err(m) = call(f, &x) {
            if m.contains("not yet implemented") {
                return Status::NotStarted;
            }
        }
    }
    match e.check {
        Check::Cases { relative, absolute } => grade_cases(e, f, &cases, relative, absolute),
        Check::Frequencies { draws } => grade_frequencies(e, f, &cases, draws, seed),
        Check::Means { draws } => grade_means(e, f, &cases, draws, seed),
    }
}

fn grade_means(e: &Exercise, f: &dyn Fn(&[f64]) -> Vec<f64>, cases: &[Case], draws: usize, seed: u64) -> Status {
    let tests: usize = cases.iter().map(|c| c.expected.len()).sum();
    let z_max = z_for_two_sided(FALSE_REJECTION / tests.max(1) as f64);
    let mut rng = crate::rng::Rng::for_item(seed, 0, 78, 0);
    let mut failing = Vec::new();
    let mut worst: Option<(f64, usize, usize)> = None; // (|z|, case, output) of the failing cases
    let mut got_means = Vec::new();
    for (ci, c) in cases.iter().enumerate() {
        let n = c.expected.len();
        let (mut sum, mut sum2) = (vec![0.0f64; n], vec![0.0f64; n]);
        for _ in 0..draws {
            let x: Vec<f64> = [&[f64::from(rng.uniform())][..], &c.input].concat();
            let got = match call(f, &x) {
                Ok(g) if g.len() == n => g,
                Ok(g) => {
                    return Status::Failing(vec![Failure { what: format!("{}: {} outputs expected", e.title, n), input: named(e.input_names, &x), expected: named(e.output_names, &c.expected), got: named(e.output_names, &g), likely: Vec::new() }]);
                }
                Err(m) => {
                    return Status::Failing(vec![Failure { what: format!("{}: your function panicked", e.title), input: named(e.input_names, &x), expected: "a value".into(), got: format!("a panic: {m}"), likely: Vec::new() }]);
                }
            };
            for k in 0..n {
                sum[k] += got[k];
                sum2[k] += got[k] * got[k];
            }
        }
        let m = draws as f64;
        let means: Vec<f64> = sum.iter().map(|s| s / m).collect();
        let mut bad = false;
        for k in 0..n {
            let var = (sum2[k] / m - means[k] * means[k]).max(0.0) * m / (m - 1.0);
            let d = (means[k] - c.expected[k]).abs();
            // An output that never varied must be exact (up to rounding).
            let z = if var > 0.0 { d / (var / m).sqrt() } else if d <= 1e-5 * c.expected[k].abs().max(means[k].abs()) + 1e-12 { 0.0 } else { f64::INFINITY };
            if z > z_max {
                bad = true;
                if worst.is_none_or(|w| z > w.0) {
                    worst = Some((z, ci, k));
                }
            }
        }
        if bad {
            failing.push((c.input.clone(), means.clone(), c.expected.clone()));
        }
        got_means.push(means);
    }
    let Some((z, ci, k)) = worst else {
        return Status::Passing(format!(
            "{} inputs × {draws} draws ({}): every output's mean within its z-test of the expected (|z| ≤ {z_max:.2}, false-rejection rate {FALSE_REJECTION} for the whole check)",
            cases.len(),
            e.inputs
        ));
    };
    let c = &cases[ci];
    Status::Failing(vec![Failure {
        what: format!(
            "{}: the mean of each output over {draws} draws per input, on {} of {} inputs ({}); a z-test per output, {tests} in all, false-rejection rate {FALSE_REJECTION} for the whole check (Bonferroni: |z| ≤ {z_max:.2}); worst: {} with |z| = {z:.1}",
            e.title,
            failing.len(),
            cases.len(),
            e.inputs,
            e.output_names.get(k).copied().unwrap_or("an output")
        ),
        input: named(&e.input_names[1..], &c.input),
        expected: format!("means {}", named(e.output_names, &c.expected)),
        got: format!("means {}", named(e.output_names, &got_means[ci])),
        likely: likely(e.mistakes, &failing),
    }])
}

fn grade_cases(e: &Exercise, f: &dyn Fn(&[f64]) -> Vec<f64>, cases: &[Case], relative: f64, absolute: f64) -> Status {
    let mut failing = Vec::new();
    let mut panicked = None;
    for c in cases {
        match call(f, &c.input) {
            Ok(got) if close(&got, &c.expected, relative, absolute) => {}
            Ok(got) => failing.push((c.input.clone(), got, c.expected.clone())),
            Err(m) => {
                panicked.get_or_insert((c.input.clone(), m));
            }
        }
    }
    if let Some((x, m)) = panicked {
        return Status::Failing(vec![Failure {
            what: format!("{}: your function panicked", e.title),
            input: named(e.input_names, &x),
            expected: "a value".into(),
            got: format!("a panic: {m}"),
            likely: Vec::new(),
        }]);
    }
    if failing.is_empty() {
        return Status::Passing(format!("{} cases ({}) within {relative:.0e} relative", cases.len(), e.inputs));
    }
    let (x, got, expected) = &failing[0];
    let mut hints = likely(e.mistakes, &failing);
    if let Some(partner) = e.partner {
        // The weights of the two techniques of a path, w(p, q) + w(q, p), must make one.
        let unbalanced = failing.iter().filter(|(x, g, _)| call(f, &partner(x)).is_ok_and(|h| g.len() == 1 && h.len() == 1 && (g[0] + h[0] - 1.0).abs() > 1e-4)).count();
        if unbalanced * 5 >= failing.len() * 4 {
            hints.push("MIS weights not summing to one: w(p, q) + w(q, p) must be 1 for every path");
        }
    }
    Status::Failing(vec![Failure {
        what: format!("{} on {} of {} cases ({})", e.title, failing.len(), cases.len(), e.inputs),
        input: named(e.input_names, x),
        expected: named(e.output_names, expected),
        got: named(e.output_names, got),
        likely: hints,
    }])
}

/// The inverse of the standard normal's two-sided tail: the |z| beyond which a normal variate lies
/// with probability `p` (bisection on erfc; accurate to 10⁻⁶ in z).
fn z_for_two_sided(p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if erfc(mid / std::f64::consts::SQRT_2) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The complementary error function (Numerical Recipes' erfcc, relative error below 1.2·10⁻⁷).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t * (-z * z - 1.265_512_23 + t * (1.000_023_68 + t * (0.374_091_96 + t * (0.096_784_18 + t * (-0.186_288_06 + t * (0.278_868_07 + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))))).exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// The false-rejection rate of a whole stochastic check.
pub const FALSE_REJECTION: f64 = 1e-3;

fn grade_frequencies(e: &Exercise, f: &dyn Fn(&[f64]) -> Vec<f64>, cases: &[Case], draws: usize, seed: u64) -> Status {
    let outcomes: usize = cases.iter().map(|c| c.expected.len()).sum();
    // Bonferroni: each of the outcomes tested at FALSE_REJECTION / outcomes.
    let z_max = z_for_two_sided(FALSE_REJECTION / outcomes.max(1) as f64);
    let mut rng = crate::rng::Rng::for_item(seed, 0, 77, 0);
    let mut worst: Option<(f64, usize, usize, f64, f64)> = None; // (|z|, case, outcome, count, expected count)
    for (ci, c) in cases.iter().enumerate() {
        let mut counts = vec![0usize; c.expected.len()];
        for _ in 0..draws {
            let u = f64::from(rng.uniform());
            let x: Vec<f64> = [&[u][..], &c.input].concat();
            let got = match call(f, &x) {
                Ok(g) => g,
                Err(m) => {
                    return Status::Failing(vec![Failure { what: format!("{}: your function panicked", e.title), input: named(e.input_names, &x), expected: "a value".into(), got: format!("a panic: {m}"), likely: Vec::new() }]);
                }
            };
            let (k, p) = (got.first().copied().unwrap_or(-1.0), got.get(1).copied().unwrap_or(f64::NAN));
            let Some(&want) = (k >= 0.0 && k.fract() == 0.0).then_some(k as usize).and_then(|k| c.expected.get(k)) else {
                return Status::Failing(vec![Failure {
                    what: format!("{}: the outcome chosen must be one of the {} given", e.title, c.expected.len()),
                    input: named(e.input_names, &x),
                    expected: format!("an index from 0 to {}", c.expected.len() - 1),
                    got: named(e.output_names, &got),
                    likely: Vec::new(),
                }]);
            };
            if !close(&[p], &[want], 1e-5, 1e-9) {
                let failing = vec![(x.clone(), got.clone(), vec![k, want])];
                return Status::Failing(vec![Failure {
                    what: format!("{}: the probability returned with the outcome chosen ({})", e.title, e.inputs),
                    input: named(e.input_names, &x),
                    expected: named(e.output_names, &[k, want]),
                    got: named(e.output_names, &got),
                    likely: likely(e.mistakes, &failing),
                }]);
            }
            counts[k as usize] += 1;
        }
        for (k, (&n, &p)) in counts.iter().zip(&c.expected).enumerate() {
            let mean = draws as f64 * p;
            let sd = (draws as f64 * p * (1.0 - p)).sqrt();
            let z = if sd > 0.0 { (n as f64 - mean).abs() / sd } else if (n as f64 - mean).abs() > 0.5 { f64::INFINITY } else { 0.0 };
            if worst.is_none_or(|w| z > w.0) {
                worst = Some((z, ci, k, n as f64, mean));
            }
        }
    }
    match worst {
        Some((z, ci, k, n, mean)) if z > z_max => {
            let c = &cases[ci];
            Status::Failing(vec![Failure {
                what: format!(
                    "{}: how often each outcome is chosen, {draws} draws per input ({}); a z-test per outcome, {outcomes} outcomes, false-rejection rate {FALSE_REJECTION} for the whole check (Bonferroni: |z| ≤ {z_max:.2})",
                    e.title, e.inputs
                ),
                input: named(&e.input_names[1..], &c.input),
                expected: format!("outcome {k} about {mean:.0} times (probability {:.6})", c.expected[k]),
                got: format!("{n:.0} times: |z| = {z:.1}"),
                likely: vec!["the choice does not follow the probabilities: pick outcome i when u falls in [P_{i−1}, P_i), P_i the running sum of the normalised weights"],
            }])
        }
        _ => Status::Passing(format!(
            "{} inputs × {draws} draws ({}): every probability returned right, every frequency within its z-test (|z| ≤ {z_max:.2}, false-rejection rate {FALSE_REJECTION} for the whole check)",
            cases.len(),
            e.inputs
        )),
    }
}

/// A chapter file as the hand-out has it: each exercise's solution (the lines between
/// `// solution ID` and `// end of solution`) replaced by the student's call in the `return …;`
/// line just above it, or, for a marker `// solution ID: CODE` (the same exercise's formula written
/// out a second time, say in a fast path), by CODE.
///
/// # Errors
/// A marker without its end, or without the student's call above it.
pub fn hand_out_text(text: &str) -> Result<String, String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if let Some(marker) = line.trim_start().strip_prefix("// solution ") {
            let indent = &line[..line.len() - line.trim_start().len()];
            let replacement = match marker.split_once(": ") {
                Some((_, code)) => code.to_string(),
                // The call: the `return CALL;` two lines up (`if on(…) {`, `return …;`, `}`).
                None => out
                    .iter()
                    .rev()
                    .take(3)
                    .find_map(|l| l.trim().strip_prefix("return ").and_then(|c| c.strip_suffix(';')).map(str::to_string))
                    .ok_or_else(|| format!("line {}: a solution without the student's call above it", i + 1))?,
            };
            out.push(format!("{indent}{replacement}"));
            let end = lines[i..].iter().position(|l| l.trim() == "// end of solution").ok_or_else(|| format!("line {}: a solution without its end", i + 1))?;
            i += end + 1;
            continue;
        }
        out.push(line.to_string());
        i += 1;
    }
    let mut s = out.join("\n");
    s.push('\n');
    Ok(s)
}

/// The exercise called `id`.
#[must_use]
pub fn find(id: &str) -> Option<&'static Exercise> {
    EXERCISES.iter().find(|e| e.id == id)
}

/// Grades the student's function of `e`.
#[must_use]
pub fn grade(e: &Exercise) -> Status {
    with_quiet_panics(|| grade_with(e, &e.student, 1))
}

/// Runs `f` with the panic message printer off (the grader reports panics itself).
pub fn with_quiet_panics<T>(f: impl FnOnce() -> T) -> T {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let out = f();
    std::panic::set_hook(hook);
    out
}

/// The report of one grade, as the student reads it.
#[must_use]
pub fn report(e: &Exercise, status: &Status) -> String {
    let mut s = format!("{} — {} (chapter {}, {})\n", e.id, e.title, e.chapter, e.file);
    match status {
        Status::NotStarted => s += &format!("  not started: {} still holds the stub (`todo!`). `cesta hint {}` for a first hint.\n", e.file, e.id),
        Status::Passing(what) => s += &format!("  passing: {what}\n  render with your code: cargo run --release -- render scenes/cornell-box.toml --algo {} --student {}\n", e.algo, e.id),
        Status::Failing(fs) => {
            for f in fs {
                s += &format!("  FAILED: {}\n    input:    {}\n    expected: {}\n    got:      {}\n", f.what, f.input, f.expected, f.got);
                if f.likely.is_empty() {
                    s += "    (no known mistake fits every failing case; `cesta hint` gives the next hint)\n";
                }
                for l in &f.likely {
                    s += &format!("    likely mistake: {l}\n");
                }
            }
        }
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Pictures: the student's image, the reference and their difference
// ---------------------------------------------------------------------------------------------

/// The scene and settings of an exercise's picture: its algorithm on the default Cornell box, small
/// and quick, fixed seed.
fn picture_render(e: &Exercise) -> Result<crate::film::Image, String> {
    use crate::options::Options;
    use crate::render::{render_with_threads, Settings, Stop};
    let s = scene("cornell-box.toml", PICTURE_SIZE);
    let mut words = e.algo.split_whitespace();
    let name = words.next().unwrap_or("pt");
    let entry = crate::chapters::find(name).ok_or_else(|| format!("no algorithm {name}"))?;
    let mut options = match name {
        "pm" => Options::new().with("gather-rays", 8).with("photons", 20_000).with("caustic-photons", 5_000),
        "pm-direct" | "ppm" => Options::new().with("photons", 20_000),
        "bpm" | "vcm" => Options::new().with("merge-radius", 0.02),
        _ => Options::new(),
    };
    // The options the exercise needs (`--cone 1.1`, `--precompute`).
    let rest: Vec<&str> = words.collect();
    for (k, w) in rest.iter().enumerate() {
        if let Some(flag) = w.strip_prefix("--") {
            let value = rest.get(k + 1).filter(|v| !v.starts_with("--")).copied().unwrap_or("");
            options.set(flag, value);
        }
    }
    let settings = Settings { seed: 5, ..Settings::default() };
    let algo = entry.build(&s, &settings, &options)?;
    let (film, _) = render_with_threads(&s, algo.as_ref(), &settings, Stop::Iterations(PICTURE_SPP), 0, false, None);
    Ok(film.image())
}

/// Runs `f` with exercise `e` switched on (the renderer using the student's function), and off
/// again afterwards, a panic in the student's code reported as an error (`when` says during what).
fn with_student<T>(e: &Exercise, when: &str, f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    let index = crate::exercises::index(e.id).ok_or("not an exercise")?;
    crate::exercises::switch(index, true);
    let out = with_quiet_panics(|| catch_unwind(AssertUnwindSafe(f)));
    crate::exercises::switch(index, false);
    out.unwrap_or_else(|_| Err(format!("your function panicked {when}")))
}

/// The side of an exercise's picture, in pixels, and its iterations.
const PICTURE_SIZE: u32 = 64;
const PICTURE_SPP: u32 = 4;

/// The committed reference image of an exercise's picture.
#[must_use]
pub fn picture_reference_path(e: &Exercise) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("exercises/expected").join(format!("{}.pfm", e.id))
}

/// The reference's picture (teacher side: the chapters' own code, every exercise off).
///
/// # Errors
/// If the render cannot be set up.
pub fn reference_picture(e: &Exercise) -> Result<crate::film::Image, String> {
    picture_render(e)
}

/// Renders the picture with the student's function switched on and writes, into `out`, the
/// student's image, the committed reference and their signed difference side by side (red where
/// the student's is brighter, blue where darker). Returns the RMSE against the reference.
///
/// # Errors
/// A panic in the student's code, a missing reference, or a file that cannot be written.
pub fn picture(e: &Exercise, out: &Path) -> Result<f64, String> {
    use crate::app::figure::Canvas;
    use crate::film::Image;
    let reference = Image::load(&picture_reference_path(e))?;
    let theirs = with_student(e, "while rendering", || picture_render(e))?;
    let cmp = crate::film::compare(&theirs, &reference)?;
    let scale = 3;
    let up = |img: &Image| {
        let (w, h) = (img.width * scale, img.height * scale);
        Image { width: w, height: h, pixels: (0..w * h).map(|i| img.pixels[((i / w / scale) * img.width + (i % w) / scale) as usize]).collect() }
    };
    // The difference, scaled so that the reference's mean maps to full colour.
    let m = reference.pixels.iter().map(|p| (p.x + p.y + p.z) / 3.0).sum::<f32>() / reference.pixels.len().max(1) as f32;
    let diff = Image {
        width: reference.width,
        height: reference.height,
        pixels: theirs
            .pixels
            .iter()
            .zip(&reference.pixels)
            .map(|(a, b)| {
                let d = ((a.x + a.y + a.z) - (b.x + b.y + b.z)) / (3.0 * m.max(1e-6));
                if d >= 0.0 { glam::Vec3A::new(d, 0.0, 0.0) } else { glam::Vec3A::new(0.0, 0.0, -d) }
            })
            .collect(),
    };
    let tiles = [(up(&theirs), "yours"), (up(&reference), "reference"), (up(&diff), "yours - reference")];
    let (tw, th) = (tiles[0].0.width, tiles[0].0.height);
    let mut canvas = Canvas::new(3 * (tw + 4), th + 24, glam::Vec3A::splat(0.02));
    for (k, (img, label)) in tiles.iter().enumerate() {
        let x = k as u32 * (tw + 4);
        canvas.blit(img, x, 20, 1.0);
        canvas.label(x, 2, label, 1);
    }
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(|x| format!("{}: {x}", dir.display()))?;
    }
    canvas.image.save(out)?;
    Ok(cmp.rmse)
}

/// The chapter's diagram of what the student's code traced (paths for chapters 1–3, photons,
/// the kd-tree, the k nearest, PPM's radii, merges), drawn with the exercise switched on into
/// `out`; `Ok(None)` where no diagram shows the exercise (chapter 7).
///
/// # Errors
/// A panic in the student's code, or a file that cannot be written.
pub fn diagram(e: &Exercise, out: &Path) -> Result<Option<String>, String> {
    let algo = e.algo.split_whitespace().next().unwrap_or("pt");
    let (kind, algo) = match e.chapter {
        1..=3 => ("paths", Some(algo)),
        4 => ("photons", None),
        5 => ("kdtree", None),
        6 => ("knn", None),
        8 => ("ppm", None),
        9 | 10 => ("vcm", Some(algo)),
        _ => return Ok(None),
    };
    let Some(entry) = crate::chapters::find_diagram(kind) else { return Ok(None) };
    let s = scene("cornell-box.toml", 96);
    let o = crate::diagram::DiagramOptions {
        algo: algo.map(str::to_string),
        settings: crate::render::Settings { seed: 5, max_length: 6, ..Default::default() },
        options: if e.chapter >= 9 { crate::options::Options::new().with("merge-radius", 0.03) } else { crate::options::Options::new() },
        photons: Some(if kind == "kdtree" { 100 } else { 3000 }),
        ..Default::default()
    };
    let drawing = with_student(e, "while the diagram was traced", || entry.diagram(&s, &o))?;
    crate::app::draw::save(&drawing, out, 480)?;
    Ok(Some(kind.to_string()))
}

// ---------------------------------------------------------------------------------------------
// Helpers for the exercises' adapters and mistake tests
// ---------------------------------------------------------------------------------------------

/// Whether `got ≈ factor · expected` in every component that is not tiny (relative 10⁻³).
#[must_use]
pub fn scaled(got: &[f64], expected: &[f64], factor: f64) -> bool {
    let mut any = false;
    for (g, e) in got.iter().zip(expected) {
        if e.abs() < 1e-12 && g.abs() < 1e-12 {
            continue;
        }
        any = true;
        if (g - factor * e).abs() > 1e-3 * (g.abs().max((factor * e).abs())) + 1e-12 {
            return false;
        }
    }
    any
}

/// A `Vec3A` from three numbers.
#[must_use]
pub fn v3(x: &[f64]) -> glam::Vec3A {
    glam::Vec3A::new(x[0] as f32, x[1] as f32, x[2] as f32)
}

/// The three numbers of a `Vec3A`.
#[must_use]
pub fn n3(v: glam::Vec3A) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

/// A shipped scene, for making inputs.
///
/// # Panics
/// If the shipped scene does not load (a broken checkout).
#[must_use]
pub fn scene(name: &str, size: u32) -> crate::scene::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name);
    let mut s = crate::load::load(&path).unwrap_or_else(|e| panic!("{e}"));
    s.camera = s.camera.with_resolution(size, size);
    s
}

/// The first non-specular hits of a grid of camera rays through `scene` (with the BSDF there).
pub fn first_hits(scene: &crate::scene::Scene, n: u32) -> Vec<crate::scene::Intersection> {
    let mut out = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let raster = glam::Vec2::new((x as f32 + 0.5) / n as f32 * scene.camera.width as f32, (y as f32 + 0.5) / n as f32 * scene.camera.height as f32);
            if let Some(hit) = scene.intersect(&scene.camera.ray(raster)) {
                if scene.bsdf(&hit).is_some_and(|b| !b.is_delta()) {
                    out.push(hit);
                }
            }
        }
    }
    out
}
