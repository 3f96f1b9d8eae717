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
use crate::options::{require, Options};
use crate::render::AlgorithmEntry;
use crate::scene::Scene;
use clap::{ArgAction, ArgMatches, Parser, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
#[command(name = "cesta", version, about = "cesta — a courseware renderer that teaches light transport step by step")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Let scene files read meshes and MTL files outside their own folder. Off by default: a scene
    /// written by someone else reads only files in its folder or below (and shows no other file's
    /// contents in its error messages).
    #[arg(long, global = true)]
    pub allow_outside_meshes: bool,
}

/// Set by the signal handler (see [`run`]) when a render is to stop and keep its work.
static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether a render is under way that stops on [`INTERRUPT`] (else a signal ends the process).
static INTERRUPT_ARMED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// `--allow-outside-meshes`, for every scene this run loads.
static ALLOW_OUTSIDE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Loads a scene file with the command line's [`LoadOptions`](crate::load::LoadOptions).
fn load(path: &Path) -> Result<Scene, crate::load::SceneError> {
    crate::load::load_with(path, crate::load::LoadOptions { allow_outside: ALLOW_OUTSIDE.load(std::sync::atomic::Ordering::Relaxed) })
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
        #[arg(long, default_value_t = 16, value_parser = iterations)]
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

/// The longest `--time` (a year, in seconds): past it a render would never end, and a
/// [`std::time::Duration`] cannot hold much more.
pub const MAX_SECONDS: f64 = 31_536_000.0;

/// The most worker threads cesta starts (`--threads`): a thread costs memory and start-up time,
/// and there are more than enough for any machine's cores.
pub const MAX_THREADS: usize = 256;

/// `--time`: seconds, finite, positive, at most [`MAX_SECONDS`].
fn seconds(text: &str) -> Result<f64, String> {
    let t: f64 = text.trim().parse().map_err(|_| "not a number of seconds".to_string())?;
    if !(t.is_finite() && t > 0.0) {
        return Err("give a positive, finite number of seconds".to_string());
    }
    if t > MAX_SECONDS {
        return Err(format!("give at most {MAX_SECONDS} seconds (a year)"));
    }
    Ok(t)
}

/// `--spp`: at least one iteration.
fn iterations(text: &str) -> Result<u32, String> {
    match text.trim().parse::<u64>() {
        Ok(0) => Err("give at least 1 iteration".to_string()),
        Ok(n) => u32::try_from(n).map_err(|_| format!("give at most {} iterations", u32::MAX)),
        Err(_) => Err("not a whole number of iterations".to_string()),
    }
}

/// `--threads`: 0 (all cores) to [`MAX_THREADS`].
fn threads(text: &str) -> Result<usize, String> {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    match text.trim().parse::<u64>() {
        Ok(n) if n <= MAX_THREADS as u64 => Ok(n as usize),
        _ => Err(format!("give 0 (all {cores} cores) to {MAX_THREADS} threads")),
    }
}

/// `--out` of a command that writes a figure, which is a PNG: `what` says which (the error names
/// the path and the format).
fn png_out(out: &Path, what: &str) -> Result<(), String> {
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    require(ext.as_deref() == Some("png"), || format!("--out {}: {what} is written as .png", out.display()))
}

fn parse_resolution(s: &str) -> Option<(u32, u32)> {
    let (w, h) = s.split_once(['x', 'X'])?;
    let (w, h) = (w.trim().parse().ok()?, h.trim().parse().ok()?);
    (w > 0 && h > 0 && w <= 16384 && h <= 16384).then_some((w, h))
}

/// `--max-length` must be at least 1 and at most [`MAX_PATH_LENGTH`](crate::load::MAX_PATH_LENGTH)
/// (an algorithm that stores lengths in fewer bits checks its own limit).
fn check_max_length(l: u32) -> Result<(), String> {
    let max = crate::load::MAX_PATH_LENGTH;
    if l < 1 {
        Err(format!("--max-length {l}: give at least 1 segment"))
    } else if l > max {
        Err(format!("--max-length {l}: give at most {max} segments (paths are stored whole)"))
    } else {
        Ok(())
    }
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

/// The memory this process may still allocate, in bytes, and what sets the limit: the smallest of
/// the address-space limit (`ulimit -v`) less what is mapped already, the control group's limit
/// (`memory.max`) less its use, and the machine's available memory and free swap. `None` where none
/// of them can be read.
#[must_use]
pub fn memory_available() -> Option<(u64, &'static str)> {
    let mut best: Option<(u64, &'static str)> = None;
    let mut consider = |bytes: u64, what: &'static str| {
        if best.is_none_or(|(b, _)| bytes < b) {
            best = Some((bytes, what));
        }
    };
    let status_kb = |text: &str, key: &str| -> Option<u64> {
        text.lines().find(|l| l.starts_with(key))?.split_whitespace().nth(1)?.parse::<u64>().ok().map(|kb| kb * 1024)
    };
    #[cfg(unix)]
    {
        let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
        // SAFETY: getrlimit writes into the struct it is given and reads nothing else.
        if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } == 0 && limit.rlim_cur != libc::RLIM_INFINITY {
            let mapped = std::fs::read_to_string("/proc/self/status").ok().and_then(|t| status_kb(&t, "VmSize:")).unwrap_or(0);
            #[allow(clippy::unnecessary_cast)] // rlim_t is u64 on Linux, not everywhere
            let current = limit.rlim_cur as u64;
            consider(current.saturating_sub(mapped), "the address-space limit (ulimit -v) less what is mapped");
        }
    }
    if let Ok(groups) = std::fs::read_to_string("/proc/self/cgroup") {
        let read = |dir: &Path, f: &str| std::fs::read_to_string(dir.join(f)).ok().and_then(|t| t.trim().parse::<u64>().ok());
        for line in groups.lines() {
            // cgroup v2 (`0::/path`, memory.max) and v1 (`N:memory:/path`, memory.limit_in_bytes).
            if let Some(path) = line.strip_prefix("0::") {
                let dir = Path::new("/sys/fs/cgroup").join(path.trim_start_matches('/'));
                if let Some(max) = read(&dir, "memory.max") {
                    consider(max.saturating_sub(read(&dir, "memory.current").unwrap_or(0)), "the control group's memory.max less its use");
                }
            } else if let Some(path) = line.split_once(":memory:").map(|(_, p)| p) {
                let dir = Path::new("/sys/fs/cgroup/memory").join(path.trim_start_matches('/'));
                if let Some(max) = read(&dir, "memory.limit_in_bytes") {
                    consider(max.saturating_sub(read(&dir, "memory.usage_in_bytes").unwrap_or(0)), "the control group's memory limit less its use");
                }
            }
        }
    }
    if let Ok(info) = std::fs::read_to_string("/proc/meminfo") {
        if let Some(avail) = status_kb(&info, "MemAvailable:") {
            consider(avail + status_kb(&info, "SwapFree:").unwrap_or(0), "the machine's available memory and free swap");
        }
    }
    best
}

/// Bytes as a person reads them: 1.5 GB, 320 MB.
#[must_use]
pub fn bytes_text(b: u64) -> String {
    let b = b as f64;
    if b >= 1e9 { format!("{:.1} GB", b / 1e9) } else if b >= 1e6 { format!("{:.0} MB", b / 1e6) } else { format!("{:.0} kB", b / 1e3) }
}

/// Refuses a render that cannot fit in memory: prints the estimate ([`memory_needed`]) and the
/// limit, and returns the exit code.
fn check_memory(scene: &Scene, name: &str, algo: &dyn crate::render::Algorithm, settings: &crate::render::Settings) -> Result<(), i32> {
    let need = crate::render::memory_needed(scene, algo, settings);
    let Some((avail, what)) = memory_available() else { return Ok(()) };
    if need > avail {
        let (w, h) = (scene.camera.width, scene.camera.height);
        let film = u64::from(w) * u64::from(h) * crate::render::ENGINE_BYTES_PER_PIXEL;
        eprintln!(
            "error: this render needs about {} ({w}×{h} pixels: {}; {name}'s photons, paths or points: {}), but {} can be allocated ({what}); give a smaller --resolution or fewer photons or light paths",
            bytes_text(need),
            bytes_text(film),
            bytes_text(need - film),
            bytes_text(avail)
        );
        return Err(EXIT_BAD_INPUT);
    }
    Ok(())
}

/// The algorithm `entry` for `scene`; on a bad option prints it and returns the exit code.
fn build(entry: &AlgorithmEntry, scene: &Scene, settings: &crate::render::Settings, options: &Options) -> Result<Box<dyn crate::render::Algorithm>, i32> {
    let algo = build_unchecked(entry, scene, settings, options)?;
    check_memory(scene, entry.name, algo.as_ref(), settings)?;
    Ok(algo)
}

/// Refuses (with the exit code) to render `scene` with `entry` at its defaults if that cannot fit
/// in memory (for `bench` and `reference`, which build their algorithms themselves).
fn check_memory_at_defaults(scene: &Scene, entry: &AlgorithmEntry) -> Result<(), i32> {
    let settings = crate::render::Settings { max_length: scene.max_length.unwrap_or(10), ..Default::default() };
    build(entry, scene, &settings, &Options::new()).map(drop)
}

/// [`build`] without the memory check (for an algorithm that is not rendered).
fn build_unchecked(entry: &AlgorithmEntry, scene: &Scene, settings: &crate::render::Settings, options: &Options) -> Result<Box<dyn crate::render::Algorithm>, i32> {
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
    if scene.lights.is_empty() {
        eprintln!("error: {}: the scene has no light (no [[lights]] entry and no object with `emission`, nor an MTL `Ke`): every image would be black", path.display());
        return Err(EXIT_BAD_INPUT);
    }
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
    ALLOW_OUTSIDE.store(cli.allow_outside_meshes, std::sync::atomic::Ordering::Relaxed);
    // Ctrl-C, SIGTERM and SIGHUP: a render that asked for it (`INTERRUPT_ARMED`) stops at the end of
    // its iteration and writes what it has; otherwise (or at the second signal) the process ends
    // here, without leaving the temporary file of a write under way.
    // A signal ignored when the program started (SIGHUP under `nohup`, SIGINT for a background job
    // of a script) stays ignored.
    #[cfg(unix)]
    let ignored: Vec<libc::c_int> = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP]
        .into_iter()
        .filter(|&sig| {
            // SAFETY: sigaction with a null new action only reads the current disposition into `old`.
            unsafe {
                let mut old: libc::sigaction = std::mem::zeroed();
                libc::sigaction(sig, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
            }
        })
        .collect();
    let _ = ctrlc::set_handler(|| {
        use std::sync::atomic::Ordering::SeqCst;
        if INTERRUPT_ARMED.load(SeqCst) && !INTERRUPT.swap(true, SeqCst) {
            return;
        }
        crate::film::remove_partial_files();
        std::process::exit(130);
    });
    #[cfg(unix)]
    for sig in ignored {
        // SAFETY: setting a signal back to SIG_IGN installs no handler.
        unsafe {
            libc::signal(sig, libc::SIG_IGN);
        }
    }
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
            let outcomes = crate::app::stress::all(&entries, spp);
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

