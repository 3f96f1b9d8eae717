//! Fuzzing the command line: every option of `render`, `montage`, `diagram`, `techniques`, `info`
//! and `compare`, as the binary declares them (clap's own description of every subcommand), with
//! each of a list of values from the edges of what it could mean and beyond, then random
//! combinations. The binary must
//! never panic, abort or hang: it ends with 0 (it did what was asked), 1 (a file could not be
//! written) or 2 (bad input, with an `error:` line). Values are either invalid or small, so a valid
//! case renders in a moment (`bench` and `reference` are left out: they render minutes of
//! references by design). Seeds are fixed; a failure prints the command line.

use cesta::rng::Rng;
use clap::CommandFactory;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Values for any option: negative, zero, non-finite, beyond u32, u64 and f32, empty, words,
/// paths to special files and outside folders, and a few small valid ones.
const VALUES: [&str; 29] = [
    "0", "-1", "1", "3", "0.5", "1e40", "1e-45", "1e-7", "nan", "inf", "-inf", "", "x", "4294967296", "99999999999999999999", "18446744073709551615",
    "1,2", "0,0", "2,2,2,2", "16x16", "0x0", "99999x1", "/dev/zero", "../../x", "d.exr", "d.png", "vcm", "pm", "bdpt",
];

const SUBCOMMANDS: [&str; 6] = ["render", "montage", "diagram", "techniques", "info", "compare"];

const TIME_LIMIT: Duration = Duration::from_secs(60);

/// An option given: `--name` and its value, if it takes one.
type Given = (String, Option<&'static str>);

/// A case's outcome: its number, exit code, stderr and time.
type Outcome = (usize, Option<i32>, String, Duration);

/// Runs `cesta ARGS` in `dir`: the exit code (`None` if killed by a signal), stderr, the time.
fn run(dir: &Path, args: &[String]) -> (Option<i32>, String, Duration) {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cesta")).args(args).current_dir(dir).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let err_pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || std::io::read_to_string(err_pipe).unwrap_or_default());
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            panic!("`cesta {}`: no end within {TIME_LIMIT:?}", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    (status.code(), reader.join().unwrap(), start.elapsed())
}

#[test]
fn random_command_lines_never_panic_or_hang() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-fuzz-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-small-spheres-sun.toml");
    let small = dir.join("small.toml");
    std::fs::write(&small, std::fs::read_to_string(&scene).unwrap().replace("resolution = [512, 512]", "resolution = [12, 12]")).unwrap();
    assert!(std::fs::read_to_string(&small).unwrap().contains("[12, 12]"), "the scene's resolution line changed; update the test");
    let mut cli = cesta::app::cli::Cli::command();
    cli.build();
    let mut rng = Rng::new(2026, 2121);
    let pick = |rng: &mut Rng, n: usize| ((rng.uniform() * n as f32) as usize).min(n.saturating_sub(1));
    let mut codes = [0usize; 3];
    let mut slowest = (Duration::ZERO, String::new());
    // Every option of every subcommand with every value on its own (the sweep), then random
    // combinations of 1 to 3 options.
    let mut plan: Vec<(&str, Vec<Given>)> = Vec::new();
    for name in SUBCOMMANDS {
        let sub = cli.find_subcommand(name).expect("a subcommand");
        for o in sub.get_arguments().filter(|a| a.get_long().is_some()) {
            let long = format!("--{}", o.get_long().unwrap_or_default());
            if o.get_num_args().is_some_and(|n| n.takes_values()) {
                for v in VALUES {
                    plan.push((name, vec![(long.clone(), Some(v))]));
                }
            } else {
                plan.push((name, vec![(long, None)]));
            }
        }
    }
    for _ in 0..120 {
        let name = SUBCOMMANDS[pick(&mut rng, SUBCOMMANDS.len())];
        let sub = cli.find_subcommand(name).expect("a subcommand");
        let options: Vec<&clap::Arg> = sub.get_arguments().filter(|a| a.get_long().is_some()).collect();
        let chosen = (0..1 + pick(&mut rng, 3))
            .map(|_| {
                let o = options[pick(&mut rng, options.len())];
                let v = o.get_num_args().is_some_and(|n| n.takes_values()).then(|| VALUES[pick(&mut rng, VALUES.len())]);
                (format!("--{}", o.get_long().unwrap_or_default()), v)
            })
            .collect();
        plan.push((name, chosen));
    }
    let mut jobs: Vec<Vec<String>> = Vec::new();
    for (case, (name, chosen)) in plan.iter().enumerate() {
        let name = *name;
        let mut args: Vec<String> = vec![name.to_string()];
        match name {
            "compare" => {
                args.push(VALUES[case % VALUES.len()].to_string());
                args.push(VALUES[(case / 3) % VALUES.len()].to_string());
            }
            _ => args.push(small.display().to_string()),
        }
        // A small render unless the case gives its own budget.
        let given = |o: &str| chosen.iter().any(|(n, _)| n == o);
        if matches!(name, "render" | "montage" | "techniques") && !given("--spp") && !given("--time") {
            args.extend(["--spp".into(), "1".into()]);
        }
        if name == "techniques" && !given("--resolution") {
            args.extend(["--resolution".into(), "8x8".into()]);
        }
        if name == "diagram" && !given("--kind") {
            args.extend(["--kind".into(), ["paths", "photons", "knn", "kdtree", "ppm", "vcm", "techniques"][case % 7].into()]);
        }
        for (o, v) in chosen {
            // A valid budget of seconds only as 0.5 s (a montage renders four algorithms).
            let v = v.map(|v| if o == "--time" && (v == "1" || v == "3") { "0.5" } else { v });
            // `--name=value`, so that values starting with `-` stay values.
            args.push(match v {
                Some(v) => format!("{o}={v}"),
                None => o.clone(),
            });
        }
        if !given("--out") && name != "info" && name != "compare" {
            args.extend(["--out".into(), if name == "render" { "out.exr".into() } else { "out.png".into() }]);
        }
        if matches!(name, "render" | "montage" | "techniques") {
            args.push("-q".into());
        }
        jobs.push(args);
    }
    // Two workers, each in its own folder (outputs are written to the working folder).
    let workers = 2;
    let results: Vec<Vec<Outcome>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let (jobs, dir) = (&jobs, dir.join(format!("worker{w}")));
                scope.spawn(move || {
                    std::fs::create_dir_all(&dir).unwrap();
                    (w..jobs.len()).step_by(workers).map(|case| {
                        let (code, err, took) = run(&dir, &jobs[case]);
                        (case, code, err, took)
                    }).collect()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (case, code, err, took) in results.into_iter().flatten() {
        let shown = format!("case {case}: cesta {}", jobs[case].join(" "));
        if took > slowest.0 {
            slowest = (took, shown.clone());
        }
        assert!(!err.contains("panicked"), "{shown}: panicked:\n{err}");
        match code {
            Some(c @ 0..=2) => {
                codes[c as usize] += 1;
                if c == 2 {
                    assert!(err.contains("error"), "{shown}: exit code 2 without an error message:\n{err}");
                }
            }
            other => panic!("{shown}: exit code {other:?} (killed by a signal or aborted):\n{err}"),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("exit codes 0/1/2: {codes:?}; slowest {:?}: {}", slowest.0, slowest.1);
    assert!(codes[0] >= 100 && codes[2] >= 1000, "the command lines are not testing both sides: {codes:?}");
}
