//! The command line, one module per subcommand: `render`, `techniques`, `montage`, `diagram`,
//! `bench` and `reference`; the small ones (`stress`, `compare`, `info`, `algorithms`) are here.
//! The algorithms' own options are not listed here: each algorithm declares them next to its code
//! and [`AlgorithmOptions`] collects them from the registry.

mod bench;
mod diagram;
mod exercises;
mod montage;
mod render;
mod techniques;

pub use bench::{BenchArgs, ReferenceArgs};

/// The five glossy reference variants of ../shared/reference-scenes.md.
pub const REFERENCE_SCENES: &str = "scenes/cornell-small-spheres-sun.toml,scenes/cornell-large-mirror-ceiling.toml,scenes/cornell-small-spheres-point.toml,scenes/cornell-small-spheres-background.toml,scenes/cornell-large-glass-point.toml";
pub use diagram::DiagramArgs;
pub use exercises::{switch_on, ExercisesArgs, GradeArgs};
pub use montage::{montage_canvas, MontageArgs};
pub use render::RenderArgs;
pub use techniques::TechniquesArgs;

use crate::chapters;
use crate::film::{compare, Image};
use crate::load::load;
use crate::options::Options;
use crate::render::AlgorithmEntry;
use crate::scene::Scene;
use clap::{ArgAction, ArgMatches, Parser, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
#[command(name = "cesta", version, about = "cesta — a courseware renderer that teaches light transport step by step")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene.
    Render(RenderArgs),
    /// The lecture's technique figure: for path lengths k = 2 … 5 every bidirectional technique
    /// (s, t) with s + t = k + 1, unweighted and MIS-weighted, scaled by 2^(k−1), in one labelled
    /// PNG; each technique image is also written on its own (linear EXR or PFM).
    Techniques(TechniquesArgs),
    /// Render one scene with several algorithms (at equal time or equal iterations) and put the
    /// images side by side in one labelled PNG, each with its iterations, time and, given a
    /// reference, its RMSE; every image is also written on its own (linear EXR).
    Montage(MontageArgs),
    /// A 2D diagram of what the renderer traced, drawn from its own samples for a seed: `paths`,
    /// `techniques`, `photons`, `knn`, `kdtree`, `ppm` or `vcm` (each drawn by its chapter's `diagram.rs`), as
    /// an orthographic view of the scene's cross-section, labelled, with a legend.
    Diagram(DiagramArgs),
    /// Run time against error: each scene with each algorithm against the clock, the error against
    /// a reference at 1, 2, 4, 8 … seconds; writes a CSV, an error-against-time plot, an
    /// equal-time montage and a relative-efficiency map per scene, and prints convergence rates.
    Bench(BenchArgs),
    /// Render (or find in the cache) the reference image of a scene, as `cesta bench` uses it.
    Reference(ReferenceArgs),
    /// The stress suite for numerical stability: scales 1e-4 … 1e4, the white furnace, extreme
    /// indices of refraction, degenerate input, tiny and huge radii, sampling at the poles; prints
    /// a table of pass/fail with the numbers (exit code 1 if a case fails).
    Stress {
        /// Algorithms, comma-separated (default: all).
        #[arg(long, value_delimiter = ',')]
        algos: Vec<String>,
        /// Iterations per render (32 × 32 pixels).
        #[arg(long, default_value_t = 16)]
        spp: u32,
    },
    /// Compare two images (PNG, EXR or PFM): RMSE, relative MSE, per-channel means.
    Compare {
        /// The image to measure.
        a: PathBuf,
        /// The reference.
        b: PathBuf,
    },
    /// Describe a scene: what it holds, which kinds of light path it can produce, what work is skipped.
    Info {
        scene: PathBuf,
    },
    /// List the algorithms, one per chapter.
    Algorithms,
    /// The exercises with their status (not started, failing, passing), in course order; `--watch`
    /// grades again on every save; `reset ID` puts a stub back; `export DIR` writes a copy for
    /// students without the solutions.
    Exercises(ExercisesArgs),
    /// Grade an exercise (exit 0 when every check passes): what was checked, on which input,
    /// expected against got, and the likely mistake. `--all --submissions DIR` grades a folder of
    /// students' copies into a CSV and an HTML table.
    Grade(GradeArgs),
    /// The next hint for an exercise (then the lecture's formula).
    Hint {
        /// The exercise, e.g. ch08-ppm-update.
        id: String,
    },
}


/// Exit code for bad input (scene files, arguments).
pub const EXIT_BAD_INPUT: i32 = 2;

fn parse_resolution(s: &str) -> Option<(u32, u32)> {
    let (w, h) = s.split_once(['x', 'X'])?;
    let (w, h) = (w.trim().parse().ok()?, h.trim().parse().ok()?);
    (w > 0 && h > 0 && w <= 16384 && h <= 16384).then_some((w, h))
}

/// `--max-length` must be at least 1 (an algorithm that stores lengths in fewer bits checks its own
/// limit).
fn check_max_length(l: u32) -> Result<(), String> {
    if l >= 1 { Ok(()) } else { Err(format!("--max-length {l}: give at least 1 segment")) }
}

/// The options the algorithms declare (`AlgorithmEntry::options`), collected from the registry:
/// each name once, its help saying which algorithms read it and with which default. The values
/// given reach the algorithm as [`Options`]; it parses and checks them itself.
#[derive(Clone, Debug, Default)]
pub struct AlgorithmOptions(pub Options);

impl clap::FromArgMatches for AlgorithmOptions {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let mut o = Options::new();
        for (spec, _) in chapters::all_options() {
            if spec.is_flag() {
                if m.get_flag(spec.name) {
                    o.set(spec.name, "");
                }
            } else if let Some(v) = m.get_one::<String>(spec.name) {
                o.set(spec.name, v);
            }
        }
        Ok(AlgorithmOptions(o))
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl clap::Args for AlgorithmOptions {
    fn augment_args(mut cmd: clap::Command) -> clap::Command {
        for (spec, users) in chapters::all_options() {
            // Each algorithm's own help where they differ (`--light-paths` means photon paths to ppm).
            let mut helps: Vec<String> = Vec::new();
            for a in chapters::ALGORITHMS {
                if let Some(s) = a.options.iter().find(|s| s.name == spec.name) {
                    let text = match s.default {
                        Some(d) => format!("{} [default: {d}]", s.help),
                        None => s.help.to_string(),
                    };
                    if !helps.contains(&text) {
                        helps.push(text);
                    }
                }
            }
            let help = format!("{} ({})", helps.join("; "), users.join(", "));
            let arg = clap::Arg::new(spec.name).long(spec.name).help(help).help_heading("Options of the algorithms");
            let arg = match spec.value {
                None => arg.action(ArgAction::SetTrue),
                Some(v) => arg.value_name(v).action(ArgAction::Set),
            };
            cmd = cmd.arg(arg);
        }
        cmd
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

/// The algorithm `entry` for `scene`; on a bad option prints it and returns the exit code.
fn build(entry: &AlgorithmEntry, scene: &Scene, settings: &crate::render::Settings, options: &Options) -> Result<Box<dyn crate::render::Algorithm>, i32> {
    entry.build(scene, settings, options).map_err(|e| {
        // An option of another algorithm: say whose it is.
        let foreign = options.names().find(|n| !entry.options.iter().any(|s| s.name == *n));
        let owners = foreign.and_then(|n| chapters::all_options().into_iter().find(|(s, _)| s.name == n)).map(|(_, users)| users.join(", "));
        match owners {
            Some(users) => eprintln!("error: {e}; it is one of {users}'s"),
            None => eprintln!("error: {e}"),
        }
        EXIT_BAD_INPUT
    })
}

/// Loads a scene and applies `--resolution`; on error prints it and returns the exit code.
fn load_scene(path: &Path, resolution: Option<&str>) -> Result<Scene, i32> {
    let mut scene = load(path).map_err(|e| {
        eprintln!("error: {e}");
        EXIT_BAD_INPUT
    })?;
    if let Some(r) = resolution {
        let Some((w, h)) = parse_resolution(r) else {
            eprintln!("error: --resolution `{r}`: give WIDTHxHEIGHT, e.g. 256x256 (1 to 16384 each)");
            return Err(EXIT_BAD_INPUT);
        };
        scene.camera = scene.camera.with_resolution(w, h);
    }
    Ok(scene)
}

/// Runs the command line; returns the process exit code.
pub fn run(cli: Cli) -> i32 {
    match cli.command {
        Command::Render(args) => render::run(args),
        Command::Exercises(args) => exercises::run_exercises(args),
        Command::Grade(args) => exercises::run_grade(args),
        Command::Hint { id } => exercises::run_hint(&id),
        Command::Techniques(args) => techniques::run(args),
        Command::Montage(args) => montage::run(args),
        Command::Diagram(args) => diagram::run(&args),
        Command::Bench(args) => bench::run_bench(args),
        Command::Reference(args) => bench::run_reference(args),
        Command::Stress { algos, spp } => {
            let mut entries = match parse_algos(&algos) {
                Ok(e) => e,
                Err(code) => return code,
            };
            if entries.is_empty() {
                entries = chapters::ALGORITHMS.iter().collect();
            }
            let outcomes = crate::app::stress::all(&entries, spp.max(1));
            print!("{}", crate::app::stress::table(&outcomes));
            i32::from(outcomes.iter().any(|o| !o.passed))
        }
        Command::Compare { a, b } => {
            let load_img = |p: &Path| Image::load(p);
            match (load_img(&a), load_img(&b)) {
                (Ok(x), Ok(y)) => match compare(&x, &y) {
                    Ok(c) => {
                        println!("rmse       {:.6}", c.rmse);
                        println!("rel_mse    {:.6}", c.rel_mse);
                        println!("mean A     {:.6} {:.6} {:.6}", c.mean_a.x, c.mean_a.y, c.mean_a.z);
                        println!("mean B     {:.6} {:.6} {:.6}", c.mean_b.x, c.mean_b.y, c.mean_b.z);
                        0
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        EXIT_BAD_INPUT
                    }
                },
                (Err(e), _) | (_, Err(e)) => {
                    eprintln!("error: {e}");
                    EXIT_BAD_INPUT
                }
            }
        }
        Command::Info { scene } => match load(&scene) {
            Ok(s) => {
                print!("{}", info_text(&scene, &s));
                0
            }
            Err(e) => {
                eprintln!("error: {e}");
                EXIT_BAD_INPUT
            }
        },
        Command::Algorithms => {
            for a in chapters::ALGORITHMS {
                println!("{:10} chapters/{:32} {}", a.name, a.chapter, a.summary);
            }
            println!("\ndiagram kinds (cesta diagram --kind):");
            for d in chapters::DIAGRAMS {
                println!("{:10} chapters/{:32} {}", d.kind, d.chapter, d.summary);
            }
            0
        }
    }
}

/// The text of `cesta info` (deterministic): the scene's analysis, then what each algorithm, at
/// its defaults, skips for it (each algorithm reports its own).
#[must_use]
pub fn info_text(path: &Path, s: &crate::scene::Scene) -> String {
    let mut out = format!("scene: {}\n", path.display());
    out += &format!("camera: {}×{}, horizontal field of view {}°\n", s.camera.width, s.camera.height, s.camera.fov_deg);
    out += &format!(
        "materials: {}\n",
        s.materials.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", ")
    );
    out += &s.info.report();
    out += "work the algorithms skip:\n";
    let settings = crate::render::Settings { max_length: s.max_length.unwrap_or(10).max(1), ..Default::default() };
    let mut any = false;
    for entry in chapters::ALGORITHMS {
        let Ok(algo) = entry.build(s, &settings, &Options::new()) else { continue };
        for skip in algo.skipped() {
            out += &format!("  {}: {skip}\n", entry.name);
            any = true;
        }
    }
    if !any {
        out += "  nothing\n";
    }
    out
}

/// The algorithms named in `--algos`; on an unknown name prints the valid ones and returns the
/// exit code.
fn parse_algos(names: &[String]) -> Result<Vec<&'static AlgorithmEntry>, i32> {
    names
        .iter()
        .map(|name| {
            chapters::find(name.trim()).ok_or_else(|| {
                let valid: Vec<&str> = chapters::ALGORITHMS.iter().map(|a| a.name).collect();
                eprintln!("error: --algos: unknown algorithm `{name}`; valid: {}", valid.join(", "));
                EXIT_BAD_INPUT
            })
        })
        .collect()
}

