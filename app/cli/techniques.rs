//! `cesta techniques`: the lecture's technique figure, every (s, t) of BDPT for paths of k segments.

use super::{build, load_scene, EXIT_BAD_INPUT};
use crate::app::figure::Canvas;
use crate::chapters;
use crate::options::Options;
use crate::render::{render_with_threads, Settings, Stop};
use crate::sampling::Heuristic;
use glam::Vec3A;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct TechniquesArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// A bidirectional algorithm (one that splits into techniques).
    #[arg(long, default_value = "bdpt")]
    pub algo: String,
    /// Iterations per technique image.
    #[arg(long, default_value_t = 16, value_parser = super::iterations)]
    pub spp: u32,
    /// Size of each technique image, as WIDTHxHEIGHT.
    #[arg(long, default_value = "160x160")]
    pub resolution: String,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0, value_parser = super::threads)]
    pub threads: usize,
    /// MIS heuristic of the weighted images.
    #[arg(long, value_enum, default_value_t = Heuristic::Power)]
    pub mis: Heuristic,
    /// Shortest path length (segments) shown.
    #[arg(long, default_value_t = 2)]
    pub min_k: u32,
    /// Longest path length (segments) shown.
    #[arg(long, default_value_t = 5)]
    pub max_k: u32,
    /// The figure (.png). The single technique images go to the folder of the same name without
    /// the extension, as k<k>-s<s>-t<t>-{mis,unweighted}.<format>, linear and unscaled.
    #[arg(long, default_value = "techniques.png")]
    pub out: PathBuf,
    /// Format of the single technique images: exr or pfm.
    #[arg(long, default_value = "exr")]
    pub format: String,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}


pub(super) fn run(args: TechniquesArgs) -> i32 {
    let Some(entry) = chapters::find(&args.algo) else {
        eprintln!("error: unknown algorithm `{}`; use bdpt", args.algo);
        return EXIT_BAD_INPUT;
    };
    let scene = match load_scene(&args.scene, Some(&args.resolution)) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if !(1..=8).contains(&args.min_k) || !(args.min_k..=8).contains(&args.max_k) {
        eprintln!("error: --min-k/--max-k: give 1 ≤ min-k ≤ max-k ≤ 8");
        return EXIT_BAD_INPUT;
    }
    let format = args.format.to_ascii_lowercase();
    if !matches!(format.as_str(), "exr" | "pfm") {
        eprintln!("error: --format {}: use exr or pfm", args.format);
        return EXIT_BAD_INPUT;
    }
    if let Err(e) = super::png_out(&args.out, "the figure") {
        eprintln!("error: {e}");
        return EXIT_BAD_INPUT;
    }
    let dir = args.out.with_extension("");
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return 1;
    }
    let max_length = scene.max_length.unwrap_or(10).max(args.max_k);
    let base = Settings { max_length, heuristic: args.mis, seed: args.seed };
    if !entry.options.iter().any(|o| o.name == "technique") {
        eprintln!("error: algorithm `{}` does not render single bidirectional techniques (it has no --technique); use --algo bdpt", entry.name);
        return EXIT_BAD_INPUT;
    }
    // Layout: one column per s, two rows (unweighted, MIS) per k; labels in a left margin.
    let (w, h) = (scene.camera.width, scene.camera.height);
    let gap = 4;
    let size = if w >= 128 { 2 } else { 1 };
    let margin = Canvas::text_width("k=5 x16", size) + gap;
    let title_h = 12 * size + gap;
    let cols = args.max_k + 2;
    let rows = 2 * (args.max_k - args.min_k + 1);
    if let Err(m) = crate::app::figure::check_figure(u64::from(margin) + u64::from(cols) * u64::from(w + gap), u64::from(title_h) + u64::from(rows) * u64::from(h + gap)) {
        eprintln!("error: {m}");
        return EXIT_BAD_INPUT;
    }
    let mut canvas = Canvas::new(margin + cols * (w + gap), title_h + rows * (h + gap), Vec3A::splat(0.02));
    let scene_name = args.scene.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    canvas.label(0, 0, &format!("{scene_name}: (s,t) techniques, {} spp, x2^(k-1)", args.spp), size);
    let mut row = 0;
    for k in args.min_k..=args.max_k {
        let scale = (1u32 << (k - 1)) as f32;
        for weighted in [false, true] {
            let y = title_h + row * (h + gap);
            canvas.label(0, y, &format!("k={k} x{}", 1u32 << (k - 1)), size);
            canvas.label(0, y + 12 * size, if weighted { "MIS" } else { "raw" }, size);
            for s in 0..=k + 1 {
                let t = k + 1 - s;
                let x = margin + s * (w + gap);
                if t == 0 {
                    canvas.fill(x, y, w, h, Vec3A::splat(0.0));
                    canvas.label(x, y, &format!("s={s} t=0"), size);
                    canvas.label(x, y + 12 * size, "no such", size);
                    canvas.label(x, y + 24 * size, "technique", size);
                    continue;
                }
                let mut options = Options::new().with("technique", format!("{s},{t}"));
                if !weighted {
                    options.set("unweighted", "");
                }
                let algo = match build(entry, &scene, &base, &options) {
                    Ok(a) => a,
                    Err(code) => return code,
                };
                let (film, _) = render_with_threads(&scene, algo.as_ref(), &base, Stop::Iterations(args.spp), args.threads, false, None);
                let image = film.image();
                let file = dir.join(format!("k{k}-s{s}-t{t}-{}.{format}", if weighted { "mis" } else { "unweighted" }));
                if let Err(e) = image.save(&file) {
                    eprintln!("error: cannot write {e}");
                    return 1;
                }
                canvas.blit(&image, x, y, scale);
                canvas.label(x, y, &format!("s={s} t={t}"), size);
                if !args.quiet {
                    eprintln!("k = {k}, (s, t) = ({s}, {t}), {}: {}", if weighted { "MIS-weighted" } else { "unweighted" }, file.display());
                }
            }
            row += 1;
        }
    }
    match canvas.image.save(&args.out) {
        Ok(()) => {
            eprintln!("wrote {} and the single images in {}", args.out.display(), dir.display());
            0
        }
        Err(e) => {
            eprintln!("error: cannot write {e}");
            1
        }
    }
}

