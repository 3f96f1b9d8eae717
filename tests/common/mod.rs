//! Helpers shared by the integration tests: scenes from text, small renders, statistics.
#![allow(dead_code)]

use cesta::film::Image;
use cesta::load::load_str;
use cesta::options::Options;
use cesta::render::{render_observed_with_threads, render_with_threads, Settings, Stop};
use cesta::scene::Scene;
use std::path::Path;

/// Every scene shipped in `scenes/`.
pub const SHIPPED_SCENES: [&str; 7] = [
    "cornell-box.toml",
    "cornell-small-spheres-sun.toml",
    "cornell-large-mirror-ceiling.toml",
    "cornell-small-spheres-point.toml",
    "cornell-small-spheres-background.toml",
    "cornell-large-glass-point.toml",
    "pool-caustic.toml",
];

/// Loads a scene from TOML text (relative OBJ paths resolve against `scenes/`).
pub fn scene_from(text: &str) -> Scene {
    load_str(text, &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// Loads a shipped scene, optionally at another resolution.
pub fn shipped(name: &str, res: Option<(u32, u32)>) -> Scene {
    let mut s = cesta::load::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap_or_else(|e| panic!("{e}"));
    if let Some((w, h)) = res {
        s.camera = s.camera.with_resolution(w, h);
    }
    s
}

/// The text of a shipped scene.
pub fn shipped_text(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
}

/// A shipped Cornell variant without its spheres (they are the last objects in the generated files).
pub fn without_spheres(name: &str) -> String {
    let t = shipped_text(name);
    let cut = t.find("[[objects]]\ntype = \"sphere\"").unwrap_or(t.len());
    let (objects, rest) = t.split_at(cut);
    // Keep the lights that follow the spheres.
    let lights = rest.find("[[lights]]").map_or("", |i| &rest[i..]);
    format!("{objects}\n{lights}")
}

/// Renders `spp` iterations with algorithm `algo`.
pub fn render(scene: &Scene, algo: &str, spp: u32, seed: u64, max_length: u32, threads: usize) -> Image {
    let settings = Settings { max_length, seed, ..Settings::default() };
    render_settings(scene, algo, spp, &settings, &Options::new(), threads)
}

/// Renders `spp` iterations with algorithm `algo` and its `options` (those it has).
pub fn render_settings(scene: &Scene, algo: &str, spp: u32, settings: &Settings, options: &Options, threads: usize) -> Image {
    let entry = cesta::chapters::find(algo).expect("algorithm");
    let a = entry.build(scene, settings, &options.restricted(entry.options)).expect("options");
    let (film, stats) = render_with_threads(scene, a.as_ref(), settings, Stop::Iterations(spp), threads, false, None);
    assert_eq!(stats.rejected, 0, "{algo}: samples rejected as non-finite or negative");
    film.image()
}

/// Mean and standard error of the mean of the pixels' channel average (pixels are independent
/// estimates, so the standard error is their standard deviation over √n).
pub fn mean_and_stderr(img: &Image) -> (f64, f64) {
    let v: Vec<f64> = img.pixels.iter().map(|p| ((p.x + p.y + p.z) / 3.0) as f64).collect();
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Means of `bs`×`bs` pixel blocks (channel average).
pub fn block_means(img: &Image, bs: u32) -> Vec<f64> {
    let (bw, bh) = (img.width / bs, img.height / bs);
    let mut out = vec![0.0; (bw * bh) as usize];
    for y in 0..bh * bs {
        for x in 0..bw * bs {
            let p = img.pixels[(y * img.width + x) as usize];
            out[((y / bs) * bw + x / bs) as usize] += ((p.x + p.y + p.z) / 3.0) as f64;
        }
    }
    let k = 1.0 / (bs * bs) as f64;
    out.iter_mut().for_each(|v| *v *= k);
    out
}

/// Welch's two-sample t-test over independent runs, block by block: returns the smallest two-sided
/// p-value times the number of blocks (Bonferroni), so `< alpha` means "the images differ".
pub fn blockwise_welch(a_runs: &[Vec<f64>], b_runs: &[Vec<f64>], scale_b: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let blocks = a_runs[0].len();
    let stats = |runs: &[Vec<f64>], k: usize, s: f64| {
        let n = runs.len() as f64;
        let m = runs.iter().map(|r| r[k] * s).sum::<f64>() / n;
        let v = runs.iter().map(|r| (r[k] * s - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, v, n)
    };
    let mut min_p: f64 = 1.0;
    for k in 0..blocks {
        let (ma, va, na) = stats(a_runs, k, 1.0);
        let (mb, vb, nb) = stats(b_runs, k, scale_b);
        let se2 = va / na + vb / nb;
        if se2 <= 0.0 {
            if (ma - mb).abs() > 1e-9 {
                min_p = 0.0;
            }
            continue;
        }
        let t = (ma - mb) / se2.sqrt();
        let dof = se2 * se2 / ((va / na).powi(2) / (na - 1.0) + (vb / nb).powi(2) / (nb - 1.0));
        let dist = StudentsT::new(0.0, 1.0, dof.max(1.0)).unwrap();
        let p = 2.0 * (1.0 - dist.cdf(t.abs()));
        min_p = min_p.min(p);
    }
    (min_p * blocks as f64).min(1.0)
}

/// [`block_rmse_unlit`] of `algo`'s image against `reference` after each of `checkpoints`
/// iterations (ascending), all from one render of `checkpoints.last()` iterations.
pub fn block_errors_at(scene: &Scene, algo: &str, settings: &Settings, options: &Options, checkpoints: &[u32], reference: &Image, bs: u32) -> Vec<f64> {
    let a = cesta::chapters::find(algo).unwrap().build(scene, settings, options).expect("options");
    let mut errors = Vec::new();
    let mut observe = |film: &cesta::film::Film, _: std::time::Duration| {
        if checkpoints.contains(&film.iterations) {
            errors.push(block_rmse_unlit(&film.image(), reference, bs));
        }
    };
    let last = *checkpoints.last().unwrap();
    render_observed_with_threads(scene, a.as_ref(), settings, Stop::Iterations(last), 0, false, None, &mut observe);
    errors
}

/// RMSE of `bs` × `bs`-pixel block means (channel averages) of `a` against `reference`, leaving out
/// blocks in which the reference sees the light (radiance ≥ 1): averaging over blocks removes most of
/// the noise, so what is left is mostly an estimator's bias.
pub fn block_rmse_unlit(a: &Image, reference: &Image, bs: u32) -> f64 {
    let (ba, br) = (block_means(a, bs), block_means(reference, bs));
    let bw = reference.width / bs;
    let mut lit = vec![false; ba.len()];
    for (i, p) in reference.pixels.iter().enumerate() {
        let (x, y) = (i as u32 % reference.width, i as u32 / reference.width);
        let b = ((y / bs) * bw + x / bs) as usize;
        if p.max_element() >= 1.0 && x / bs < bw && b < lit.len() {
            lit[b] = true;
        }
    }
    let (mut s, mut n) = (0.0, 0);
    for ((a, r), l) in ba.iter().zip(&br).zip(&lit) {
        if !l {
            s += (a - r) * (a - r);
            n += 1;
        }
    }
    (s / n as f64).sqrt()
}

/// Mean channel average of the pool floor seen through the water in a 48 × 48 render of
/// `pool-caustic.toml` (the centre of the image).
pub fn pool_floor_mean(img: &Image) -> f64 {
    let mut s = 0.0f64;
    for y in 16..32 {
        for x in 12..36 {
            let p = img.pixels[(y * img.width + x) as usize];
            s += ((p.x + p.y + p.z) / 3.0) as f64;
        }
    }
    s / (16.0 * 24.0)
}

/// Makes `command`'s process start with `signal` at its default action, whatever this test was
/// given: a shell without job control starts a background job with SIGINT ignored, and cesta leaves
/// an ignored signal ignored (as nohup expects), so a render the test interrupts would never stop.
#[cfg(unix)]
pub fn default_signal(command: &mut std::process::Command, signal: libc::c_int) {
    use std::os::unix::process::CommandExt;
    // SAFETY: between fork and exec the closure only calls signal(2), which is async-signal-safe.
    unsafe {
        command.pre_exec(move || {
            libc::signal(signal, libc::SIG_DFL);
            Ok(())
        });
    }
}

/// Waits for `child` to end, at most `limit`; kills it (and waits for it to go) and returns false
/// if it has not.
pub fn wait_at_most(child: &mut std::process::Child, limit: std::time::Duration) -> bool {
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return false;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    true
}
