//! `cesta montage`: one scene with several algorithms, side by side in one labelled PNG.

use super::{build, load_scene, parse_algos, AlgorithmOptions, EXIT_BAD_INPUT};
use crate::app::figure::Canvas;
use crate::film::{compare, Image};
use crate::render::{render_with_threads, Settings, Stop};
use glam::Vec3A;
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args, Debug)]
pub struct MontageArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// The algorithms, comma-separated, in the order shown (see `cesta algorithms`). An entry may
    /// carry options of its own after `+`: `pm,pm+glossy-threshold=50` shows `pm` twice, the
    /// second with `--glossy-threshold 50` (a flag without `=`).
    #[arg(long, value_delimiter = ',', default_value = "pt,bdpt,ppm,vcm")]
    pub algos: Vec<String>,
    /// Seconds per algorithm (equal time; whole iterations, at least one).
    #[arg(long, conflicts_with = "spp", value_parser = super::seconds)]
    pub time: Option<f64>,
    /// Iterations per algorithm instead (equal samples). Default 16 unless --time is given.
    #[arg(long, value_parser = super::iterations)]
    pub spp: Option<u32>,
    /// A reference image (EXR or PFM, the scene's resolution) to measure each image against.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Override the scene's resolution, as WIDTHxHEIGHT.
    #[arg(long)]
    pub resolution: Option<String>,
    /// Tiles per row (default: all in one row).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub columns: Option<u32>,
    /// Show (and measure) only this part of each image, as X,Y,WIDTH,HEIGHT in pixels of the
    /// render (after --resolution); each tile is enlarged to at least 256 pixels wide.
    #[arg(long)]
    pub crop: Option<String>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0, value_parser = super::threads)]
    pub threads: usize,
    /// The figure (.png); the single images go to the folder of the same name without the
    /// extension, as <algo>.exr.
    #[arg(long, default_value = "montage.png")]
    pub out: PathBuf,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Options of the algorithms; each algorithm gets those it has.
    #[command(flatten)]
    pub algorithm: AlgorithmOptions,
}


pub(super) fn run(args: MontageArgs) -> i32 {
    // Each entry: the algorithm's name, then its own options after `+`.
    let names: Vec<String> = args.algos.iter().map(|a| a.split('+').next().unwrap_or("").to_string()).collect();
    let own: Vec<Vec<(String, String)>> = args
        .algos
        .iter()
        .map(|a| a.split('+').skip(1).map(|o| o.split_once('=').map_or((o.trim().to_string(), String::new()), |(k, v)| (k.trim().to_string(), v.trim().to_string()))).collect())
        .collect();
    let entries = match parse_algos(&names) {
        Ok(e) => e,
        Err(code) => return code,
    };
    if entries.is_empty() {
        eprintln!("error: --algos: give at least one algorithm");
        return EXIT_BAD_INPUT;
    }
    let stop = match (args.spp, args.time) {
        (Some(n), _) => Stop::Iterations(n),
        (None, Some(t)) => Stop::Time(Duration::from_secs_f64(t)),
        (None, None) => Stop::Iterations(16),
    };
    if let Err(e) = super::png_out(&args.out, "the figure") {
        eprintln!("error: {e}");
        return EXIT_BAD_INPUT;
    }
    let scene = match load_scene(&args.scene, args.resolution.as_deref()) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let reference = match &args.reference {
        None => None,
        Some(p) => match Image::load(p) {
            Ok(r) if r.width == scene.camera.width && r.height == scene.camera.height => Some(r),
            Ok(r) => {
                eprintln!("error: --reference {}: {}×{}, but the render is {}×{}", p.display(), r.width, r.height, scene.camera.width, scene.camera.height);
                return EXIT_BAD_INPUT;
            }
            Err(e) => {
                eprintln!("error: --reference: {e}");
                return EXIT_BAD_INPUT;
            }
        },
    };
    let crop = match args.crop.as_deref().map(|c| parse_crop(c, scene.camera.width, scene.camera.height)) {
        None => None,
        Some(Ok(c)) => Some(c),
        Some(Err(m)) => {
            eprintln!("error: --crop {}: {m}", args.crop.as_deref().unwrap_or(""));
            return EXIT_BAD_INPUT;
        }
    };
    let reference = reference.map(|r| crop.map_or(r.clone(), |c| cropped(&r, c)));
    let dir = args.out.with_extension("");
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return 1;
    }
    let scene_name = args.scene.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let budget = match stop {
        Stop::Time(t) => format!("{:.0} s each", t.as_secs_f64()),
        Stop::Iterations(n) => format!("{n} iterations each"),
    };
    let scene_max = scene.max_length.unwrap_or(10);
    let mut tiles = Vec::new();
    // Every entry's options checked before anything renders.
    let mut entry_options = Vec::new();
    for (k, entry) in entries.iter().enumerate() {
        let mut options = args.algorithm.0.restricted(entry.options);
        for (name, value) in &own[k] {
            if !entry.options.iter().any(|o| o.name == name.as_str()) {
                let valid: Vec<&str> = entry.options.iter().map(|o| o.name).collect();
                eprintln!("error: --algos {}: `{name}` is not an option of {} (its options: {})", args.algos[k], entry.name, valid.join(", "));
                return EXIT_BAD_INPUT;
            }
            options.set(name, value);
        }
        entry_options.push(options);
    }
    // The figure's size, before anything renders.
    {
        let (w, h) = crop.map_or((u64::from(scene.camera.width), u64::from(scene.camera.height)), |(_, _, w, h)| {
            let k = u64::from(enlargement(w, h));
            (u64::from(w) * k, u64::from(h) * k)
        });
        let n = entries.len() as u64;
        let columns = u64::from(args.columns.unwrap_or(n as u32)).clamp(1, n);
        if let Err(m) = crate::app::figure::check_figure(columns * (w + 4), n.div_ceil(columns) * (h + 80)) {
            eprintln!("error: {m}");
            return EXIT_BAD_INPUT;
        }
    }
    // Every entry built (options checked, memory estimated) before anything renders.
    let settings = Settings { max_length: scene_max, seed: args.seed, ..Settings::default() };
    let mut algos = Vec::new();
    for (k, entry) in entries.iter().enumerate() {
        match build(entry, &scene, &settings, &entry_options[k]) {
            Ok(a) => algos.push(a),
            Err(code) => return code,
        }
    }
    for (k, algo) in algos.into_iter().enumerate() {
        // The tile's name: the entry as given (`pm+glossy-threshold=50`); its single image's file
        // the same with anything but letters, digits and `+=-_.,` replaced, so it stays in `dir`.
        let label = args.algos[k].trim().to_string();
        let file_name: String = label.chars().map(|c| if c.is_ascii_alphanumeric() || "+=-_.,".contains(c) { c } else { '_' }).collect();
        let (film, stats) = render_with_threads(&scene, algo.as_ref(), &settings, stop, args.threads, false, None);
        let full = film.image();
        let file = dir.join(format!("{file_name}.exr"));
        if let Err(e) = full.save(&file) {
            eprintln!("error: cannot write {e}");
            return 1;
        }
        let image = crop.map_or(full.clone(), |c| cropped(&full, c));
        let mut caption = vec![label.replace('+', " --").replace('=', " "), format!("{} it, {:.1} s", stats.iterations, stats.seconds)];
        let error = reference.as_ref().and_then(|r| compare(&image, r).ok());
        if let Some(c) = &error {
            caption.push(format!("RMSE {:.4}", c.rmse));
        }
        if !args.quiet {
            let e = error.map_or_else(String::new, |c| format!(", RMSE {:.5}, relative MSE {:.5}", c.rmse, c.rel_mse));
            eprintln!("{label}: {} iterations in {:.2} s{e}: {}", stats.iterations, stats.seconds, file.display());
        }
        tiles.push((image, caption));
    }
    if let Some((x, y, w, h)) = crop {
        let k = enlargement(w, h);
        for (img, caption) in &mut tiles {
            *img = Image { width: w * k, height: h * k, pixels: (0..w * k * h * k).map(|i| img.pixels[((i / (w * k) / k) * w + (i % (w * k)) / k) as usize]).collect() };
            caption.push(format!("crop {x},{y} {w}x{h}"));
        }
    }
    let canvas = montage_canvas(&format!("{scene_name}: {budget}"), &tiles, args.columns.unwrap_or(entries.len() as u32));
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

/// How many times a `w` × `h` crop is enlarged (nearest pixel), so that a reader sees its pixels:
/// to at least 256 pixels wide, but to at most 4096 pixels a side.
fn enlargement(w: u32, h: u32) -> u32 {
    256u32.div_ceil(w).min(4096 / w.max(h).min(4096)).max(1)
}

/// `X,Y,W,H` within a `width` × `height` image.
fn parse_crop(text: &str, width: u32, height: u32) -> Result<(u32, u32, u32, u32), String> {
    let v: Vec<u32> = text.split(',').map(|p| p.trim().parse::<u32>()).collect::<Result<_, _>>().map_err(|_| "give X,Y,WIDTH,HEIGHT as four whole numbers".to_string())?;
    let [x, y, w, h] = v[..] else { return Err("give X,Y,WIDTH,HEIGHT as four whole numbers".into()) };
    if w == 0 || h == 0 || u64::from(x) + u64::from(w) > u64::from(width) || u64::from(y) + u64::from(h) > u64::from(height) {
        return Err(format!("the crop must be non-empty and inside the {width}×{height} image"));
    }
    Ok((x, y, w, h))
}

/// The part (x, y, w, h) of `img`.
fn cropped(img: &Image, (x, y, w, h): (u32, u32, u32, u32)) -> Image {
    Image { width: w, height: h, pixels: (0..w * h).map(|i| img.pixels[((y + i / w) * img.width + x + i % w) as usize]).collect() }
}

/// Tiles side by side (`columns` a row) under a title, each with its caption lines below it.
pub fn montage_canvas(title: &str, tiles: &[(Image, Vec<String>)], columns: u32) -> Canvas {
    let (w, h) = tiles.first().map_or((1, 1), |(i, _)| (i.width, i.height));
    let columns = columns.clamp(1, tiles.len().max(1) as u32);
    let rows = (tiles.len() as u32).div_ceil(columns);
    let size = if w >= 256 { 2 } else { 1 };
    let (gap, line) = (4, 10 * size);
    let lines = tiles.iter().map(|(_, c)| c.len() as u32).max().unwrap_or(0);
    let title_h = line + gap;
    let caption_h = lines * line + gap;
    let mut canvas = Canvas::new(columns * (w + gap), title_h + rows * (h + caption_h + gap), Vec3A::splat(0.02));
    canvas.label(0, 0, title, size);
    for (i, (image, caption)) in tiles.iter().enumerate() {
        let (col, row) = (i as u32 % columns, i as u32 / columns);
        let (x, y) = (col * (w + gap), title_h + row * (h + caption_h + gap));
        canvas.blit(image, x, y, 1.0);
        for (k, text) in caption.iter().enumerate() {
            // A caption too long for its tile at this size is written smaller.
            let fits = (text.chars().count() as u32 * 8 + 2) * size <= w + gap;
            canvas.label(x, y + h + k as u32 * line, text, if fits { size } else { 1 });
        }
    }
    canvas
}

