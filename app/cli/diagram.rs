//! `cesta diagram`: a chapter's 2D diagram of what the renderer traced, drawn to PNG.

use super::{check_max_length, load_scene, EXIT_BAD_INPUT};
use crate::chapters;
use crate::diagram::DiagramOptions;
use crate::options::Options;
use crate::render::Settings;
use crate::sampling::Heuristic;
use std::path::PathBuf;

/// The most photons a diagram traces (`--photons`): more are not legible.
pub const MAX_DIAGRAM_PHOTONS: u64 = 1_000_000;

#[derive(clap::Args, Debug)]
pub struct DiagramArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// What to draw: paths, techniques, photons, knn, kdtree, ppm or vcm.
    #[arg(long)]
    pub kind: String,
    /// The algorithm whose paths are drawn (`paths`: pt, lt, bdpt, bpm or vcm; `vcm`: vcm or bpm).
    #[arg(long)]
    pub algo: Option<String>,
    /// The pixel X,Y whose sample (or surface point) is drawn. Default: the middle of the lower
    /// third of the image.
    #[arg(long)]
    pub pixel: Option<String>,
    /// Draw the samples of N pixels (1 to 64) spread over the image, or N light paths with
    /// `--algo lt` (default 4).
    #[arg(long, conflicts_with = "pixel")]
    pub paths: Option<u32>,
    /// Orthographic view: front, side or top (default: side for paths, the surface seen face on
    /// for knn, kdtree and ppm, front for photons).
    #[arg(long)]
    pub view: Option<String>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Longest path (segments).
    #[arg(long)]
    pub max_length: Option<u32>,
    /// Photons per map (`photons`), in the map (`knn`), on the surface (`kdtree`), per pass (`ppm`).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_DIAGRAM_PHOTONS))]
    pub photons: Option<u64>,
    /// Nearest photons (`knn`; default: the radiance estimate's, chapter 6's `--k`).
    #[arg(long)]
    pub k: Option<usize>,
    /// Vertex merging's initial radius as a fraction of the scene's radius (`vcm`, `paths` of bpm
    /// and vcm; default the renderer's 0.003). A larger one draws more merges, but it is another
    /// estimator: the MIS weights shown change with it.
    #[arg(long)]
    pub merge_radius: Option<String>,
    /// MIS heuristic (`techniques`).
    #[arg(long, value_enum, default_value_t = Heuristic::Power)]
    pub mis: Heuristic,
    /// Pixels of each panel's side (160 to 4096).
    #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(160..=4096))]
    pub size: u32,
    /// The figure (.png).
    #[arg(long)]
    pub out: PathBuf,
    /// Also print what the figure draws, as text (the snapshot the tests compare).
    #[arg(long)]
    pub print: bool,
}


pub(super) fn run(args: &DiagramArgs) -> i32 {
    let bad = |m: String| {
        eprintln!("error: {m}");
        EXIT_BAD_INPUT
    };
    let scene = match load_scene(&args.scene, None) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let pixel = match args.pixel.as_deref().map(parse_pixel) {
        Some(Err(m)) => return bad(m),
        Some(Ok(p)) => Some(p),
        None => None,
    };
    let view = match args.view.as_deref().map(crate::diagram::View::parse) {
        Some(Err(m)) => return bad(format!("--view: {m}")),
        Some(Ok(v)) => Some(v),
        None => None,
    };
    let Some(kind) = chapters::find_diagram(&args.kind) else {
        let kinds: Vec<&str> = chapters::DIAGRAMS.iter().map(|d| d.kind).collect();
        return bad(format!("--kind `{}`: valid kinds are {}", args.kind, kinds.join(", ")));
    };
    let mut settings = Settings { seed: args.seed, heuristic: args.mis, ..Settings::default() };
    settings.max_length = args.max_length.or(scene.max_length).unwrap_or(settings.max_length);
    if let Err(m) = check_max_length(settings.max_length) {
        return bad(m);
    }
    let mut options = Options::new();
    if let Some(k) = args.k {
        options.set("k", k);
    }
    if let Some(r) = &args.merge_radius {
        options.set("merge-radius", r);
    }
    if let Err(e) = super::png_out(&args.out, "a diagram") {
        return bad(e);
    }
    // Diagrams that record paths render frames at the scene's resolution: refuse what cannot fit
    // (counted for vcm, the largest).
    if let Some(vcm) = chapters::find("vcm") {
        if let Err(code) = super::check_memory_at_defaults(&scene, vcm) {
            return code;
        }
    }
    let o = DiagramOptions { algo: args.algo.clone(), pixel, paths: args.paths, view, settings, options, photons: args.photons };
    let drawing = match kind.diagram(&scene, &o) {
        Ok(d) => d,
        Err(m) => return bad(m),
    };
    if args.print {
        print!("{}", drawing.snapshot());
    }
    match crate::app::draw::save(&drawing, &args.out, args.size) {
        Ok(()) => {
            eprintln!("wrote {}", args.out.display());
            0
        }
        Err(e) => {
            eprintln!("error: cannot write {}: {e}", args.out.display());
            1
        }
    }
}

/// Parses `X,Y` for `--pixel`.
fn parse_pixel(text: &str) -> Result<glam::UVec2, String> {
    let parse = |x: &str| x.trim().parse::<u32>().ok();
    text.split_once(',')
        .and_then(|(a, b)| Some(glam::UVec2::new(parse(a)?, parse(b)?)))
        .ok_or_else(|| format!("--pixel `{text}`: give X,Y as two whole numbers, e.g. 256,400"))
}

