//! `cesta exercises`, `cesta grade` and `cesta hint`: the course's exercises as a student and a
//! teacher use them.

use super::EXIT_BAD_INPUT;
use crate::app::exercises::{self, find, grade, report, Exercise, Status, EXERCISES};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

#[derive(clap::Args, Debug)]
pub struct ExercisesArgs {
    #[command(subcommand)]
    pub action: Option<ExercisesAction>,
    /// Grade again whenever an exercise file is saved (rebuilds with cargo; Ctrl-C ends).
    #[arg(long)]
    pub watch: bool,
}

#[derive(clap::Subcommand, Debug)]
pub enum ExercisesAction {
    /// Put an exercise's stub back (its file as it was handed out); `--all` for every one.
    Reset {
        /// The exercise, e.g. ch08-ppm-update.
        id: Option<String>,
        #[arg(long, conflicts_with = "id")]
        all: bool,
    },
    /// Write a copy of the course for students into DIR: the chapters' own code of every exercise
    /// replaced by a call to the student's function, without the tests. Grading needs only the
    /// committed expected values, so the copy grades as this one does.
    Export {
        dir: PathBuf,
    },
}

#[derive(clap::Args, Debug)]
pub struct GradeArgs {
    /// The exercise to grade, e.g. ch08-ppm-update (see `cesta exercises`).
    pub id: Option<String>,
    /// Grade every exercise.
    #[arg(long, conflicts_with = "id")]
    pub all: bool,
    /// Teacher mode: grade every student's copy in the folders of DIR (each a copy of the course);
    /// writes grades.csv and grades.html into DIR.
    #[arg(long, requires = "all")]
    pub submissions: Option<PathBuf>,
    /// Print one CSV line per exercise (id,status,message) instead of the report.
    #[arg(long)]
    pub csv: bool,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn lookup(id: &str) -> Result<&'static Exercise, i32> {
    find(id).ok_or_else(|| {
        let ids: Vec<&str> = EXERCISES.iter().map(|e| e.id).collect();
        eprintln!("error: no exercise `{id}`; the exercises are {}", ids.join(", "));
        EXIT_BAD_INPUT
    })
}

/// `cesta exercises`.
pub(super) fn run_exercises(args: ExercisesArgs) -> i32 {
    match args.action {
        Some(ExercisesAction::Reset { id, all }) => reset(id.as_deref(), all),
        Some(ExercisesAction::Export { dir }) => export(&dir),
        None if args.watch => watch(),
        None => {
            print!("{}", status_table());
            0
        }
    }
}

/// Every exercise with its status, in course order.
fn status_table() -> String {
    let mut s = format!("{:24} {:12} {}\n", "exercise", "status", "what");
    let mut passing = 0;
    for e in &EXERCISES {
        let status = grade(e);
        passing += usize::from(matches!(status, Status::Passing(_)));
        s += &format!("{:24} {:12} ch. {:2}: {} ({})\n", e.id, status.label(), e.chapter, e.title, e.file);
    }
    s += &format!("{passing} of {} passing. `cesta grade ID` for the details, `cesta hint ID` for a hint.\n", EXERCISES.len());
    s
}

fn reset(id: Option<&str>, all: bool) -> i32 {
    let targets: Vec<&Exercise> = if all {
        EXERCISES.iter().collect()
    } else {
        match id.map(lookup) {
            Some(Ok(e)) => vec![e],
            Some(Err(code)) => return code,
            None => {
                eprintln!("error: give the exercise to reset, or --all");
                return EXIT_BAD_INPUT;
            }
        }
    };
    for e in targets {
        let path = root().join(e.file);
        if let Err(m) = crate::film::write_atomically(&path, |tmp| std::fs::write(tmp, e.stub()).map_err(|x| x.to_string())) {
            eprintln!("error: cannot write {}: {m}", path.display());
            return 1;
        }
        eprintln!("reset {} ({})", e.id, e.file);
    }
    0
}

/// `cesta hint ID`: the next hint (the progress is kept in `.cesta/hints`).
pub(super) fn run_hint(id: &str) -> i32 {
    let e = match lookup(id) {
        Ok(e) => e,
        Err(code) => return code,
    };
    let file = root().join(".cesta").join("hints");
    let text = std::fs::read_to_string(&file).unwrap_or_default();
    let mut seen: Vec<(String, usize)> = text.lines().filter_map(|l| l.split_once(' ').and_then(|(a, b)| Some((a.to_string(), b.parse().ok()?)))).collect();
    let given = seen.iter().find(|(a, _)| a == e.id).map_or(0, |(_, n)| *n);
    let next = given.min(e.hints.len().saturating_sub(1));
    println!("{} — hint {} of {}: {}", e.id, next + 1, e.hints.len(), e.hints[next]);
    if given + 1 >= e.hints.len() {
        println!("That was the last hint. The lecture's formula: {}", e.formula);
    }
    match seen.iter_mut().find(|(a, _)| a == e.id) {
        Some(entry) => entry.1 = (given + 1).min(e.hints.len()),
        None => seen.push((e.id.to_string(), 1)),
    }
    let out: String = seen.iter().map(|(a, n)| format!("{a} {n}\n")).collect();
    if std::fs::create_dir_all(file.parent().unwrap_or(root())).and_then(|()| std::fs::write(&file, out)).is_err() {
        eprintln!("note: could not remember the hints given in {}", file.display());
    }
    0
}

/// `cesta grade`.
pub(super) fn run_grade(args: GradeArgs) -> i32 {
    if let Some(dir) = &args.submissions {
        return teacher(dir);
    }
    let targets: Vec<&Exercise> = if args.all {
        EXERCISES.iter().collect()
    } else {
        match args.id.as_deref().map(lookup) {
            Some(Ok(e)) => vec![e],
            Some(Err(code)) => return code,
            None => {
                eprintln!("error: give the exercise to grade (see `cesta exercises`), or --all");
                return EXIT_BAD_INPUT;
            }
        }
    };
    let mut all_pass = true;
    for e in targets {
        let status = grade(e);
        all_pass &= matches!(status, Status::Passing(_));
        if args.csv {
            let message = match &status {
                Status::Failing(f) => f.first().map_or_else(String::new, |f| f.likely.first().map_or_else(|| f.what.clone(), |l| (*l).to_string())),
                _ => String::new(),
            };
            println!("{},{},\"{}\"", e.id, status.label(), message.replace('"', "'"));
        } else {
            print!("{}", report(e, &status));
            // The picture, once there is code to render with.
            if !matches!(status, Status::NotStarted) {
                let pictures = root().join(".cesta").join("pictures");
                let out = pictures.join(format!("{}.png", e.id));
                match exercises::picture(e, &out) {
                    Ok(rmse) => println!("  picture: {} (your image, the reference, the difference; {} on the default box, RMSE {rmse:.4})", out.display(), e.algo),
                    Err(m) => println!("  picture: none ({m})"),
                }
                let out = pictures.join(format!("{}-diagram.png", e.id));
                match exercises::diagram(e, &out) {
                    Ok(Some(kind)) => println!("  diagram: {} (the `{kind}` diagram of what your code traced)", out.display()),
                    Ok(None) => {}
                    Err(m) => println!("  diagram: none ({m})"),
                }
            }
        }
    }
    i32::from(!all_pass)
}

/// The modification times of the exercise files.
fn stamps() -> Vec<Option<SystemTime>> {
    EXERCISES.iter().map(|e| std::fs::metadata(root().join(e.file)).and_then(|m| m.modified()).ok()).collect()
}

fn watch() -> i32 {
    eprintln!("watching {} for changes (Ctrl-C ends) …", root().join("exercises").display());
    let mut last = stamps();
    print!("{}", status_table());
    loop {
        std::thread::sleep(Duration::from_millis(500));
        let now = stamps();
        if now == last {
            continue;
        }
        last = now;
        eprintln!("\na file changed: rebuilding and grading …");
        // A new build of the course with the changed file, then its status list.
        let status = std::process::Command::new("cargo").args(["run", "--release", "--quiet", "--", "exercises"]).current_dir(root()).status();
        if !status.is_ok_and(|s| s.code().is_some()) {
            eprintln!("error: could not run cargo");
        }
    }
}

fn copy_tree(from: &Path, to: &Path, skip: &[&str]) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from)? {
        let entry = entry?;
        let name = entry.file_name();
        let name_s = name.to_string_lossy();
        if skip.iter().any(|s| *s == name_s) {
            continue;
        }
        let (src, dst) = (entry.path(), to.join(&name));
        let kind = entry.file_type()?;
        if kind.is_dir() {
            copy_tree(&src, &dst, &[])?;
        } else if kind.is_file() {
            std::fs::copy(&src, &dst)?;
        }
    }
    Ok(())
}

fn export(dir: &Path) -> i32 {
    if dir.exists() && std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_some()) {
        eprintln!("error: {}: the folder exists and is not empty; give a new one", dir.display());
        return EXIT_BAD_INPUT;
    }
    if let Err(e) = copy_tree(root(), dir, &["target", ".git", ".cesta", ".cesta-cache", "tests", "bench-out"]) {
        eprintln!("error: copying the course to {}: {e}", dir.display());
        return 1;
    }
    // The chapters' own solutions out, the stubs in.
    let mut stripped = 0;
    let mut stack = vec![dir.join("chapters")];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for entry in entries.flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).unwrap_or_default();
                if !text.contains("// solution ") {
                    continue;
                }
                match crate::app::exercises::hand_out_text(&text) {
                    Ok(t) => {
                        stripped += text.matches("// solution ").count();
                        if let Err(e) = std::fs::write(&p, t) {
                            eprintln!("error: {}: {e}", p.display());
                            return 1;
                        }
                    }
                    Err(m) => {
                        eprintln!("error: {}: {m}", p.display());
                        return 1;
                    }
                }
            }
        }
    }
    for e in &EXERCISES {
        if let Err(x) = std::fs::write(dir.join(e.file), e.stub()) {
            eprintln!("error: {}: {x}", dir.join(e.file).display());
            return 1;
        }
    }
    println!("wrote the course without its {stripped} solutions to {} (build it with `cargo build --release`; `cargo run --release -- exercises` lists the exercises)", dir.display());
    0
}

/// Teacher mode: every folder of `dir` is a student's copy of the course. Their exercise files
/// (only those: the rest of the course is the teacher's) are put in turn into one hand-out copy in
/// `dir/.cesta-grading-copy`, which is built and graded; one build folder serves all, so only the
/// course itself compiles again for each student.
fn teacher(dir: &Path) -> i32 {
    let mut students: Vec<PathBuf> = match std::fs::read_dir(dir) {
        // Every folder with a copy of the course, less the grader's own (`.cesta-grading-…`).
        Ok(d) => d.flatten().map(|e| e.path()).filter(|p| p.join("Cargo.toml").is_file() && !p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.'))).collect(),
        Err(e) => {
            eprintln!("error: --submissions {}: {e}", dir.display());
            return EXIT_BAD_INPUT;
        }
    };
    students.sort();
    if students.is_empty() {
        eprintln!("error: --submissions {}: no folder in it holds a copy of the course (a Cargo.toml)", dir.display());
        return EXIT_BAD_INPUT;
    }
    // The build folder: the teacher's CARGO_TARGET_DIR if set (shared with other builds), else one
    // beside the submissions.
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| dir.join(".cesta-grading-target"), PathBuf::from);
    let copy = dir.join(".cesta-grading-copy");
    if !copy.join("Cargo.toml").is_file() && export(&copy) != 0 {
        return 1;
    }
    // Per student: (exercise, status, message) for each exercise.
    let mut rows: Vec<Graded> = Vec::new();
    for s in &students {
        let name = s.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        eprintln!("grading {name} …");
        // The student's exercise files into the copy (a missing one: the stub). Written anew, so
        // that cargo sees them changed even where two students handed in the same text.
        for e in &EXERCISES {
            // Read only regular files of at most 1 MB (a hand-in may be a pipe, a device or a
            // link to one); anything else is graded as not handed in, and said.
            let handed_in = s.join(e.file);
            let link = handed_in.symlink_metadata().is_ok_and(|m| m.file_type().is_symlink());
            let text = match (if link { Err("it is a link: hand in the file itself".to_string()) } else { crate::load::read_regular(&handed_in, 1 << 20) }).and_then(|b| String::from_utf8(b).map_err(|_| "it is not UTF-8 text".to_string())) {
                Ok(t) => t,
                Err(why) => {
                    if handed_in.symlink_metadata().is_ok() {
                        eprintln!("warning: {}: {why}; graded as not handed in", handed_in.display());
                    }
                    e.stub()
                }
            };
            if let Err(x) = std::fs::write(copy.join(e.file), text) {
                eprintln!("error: {}: {x}", copy.join(e.file).display());
                return 1;
            }
        }
        let out = std::process::Command::new("cargo")
            .args(["run", "--release", "--quiet", "--manifest-path"])
            .arg(copy.join("Cargo.toml"))
            .args(["--", "grade", "--all", "--csv"])
            .env("CARGO_TARGET_DIR", &target)
            .output();
        let lines = match out {
            Ok(o) if !o.stdout.is_empty() => String::from_utf8_lossy(&o.stdout).into_owned(),
            Ok(o) => {
                let err = String::from_utf8_lossy(&o.stderr);
                let first = err.lines().find(|l| l.starts_with("error")).unwrap_or("it does not build").to_string();
                EXERCISES.iter().map(|e| format!("{},does not build,\"{}\"\n", e.id, first.replace('"', "'"))).collect()
            }
            Err(e) => {
                eprintln!("error: cannot run cargo: {e}");
                return 1;
            }
        };
        let parsed = lines
            .lines()
            .filter_map(|l| {
                let mut it = l.splitn(3, ',');
                Some((it.next()?.to_string(), it.next()?.to_string(), it.next().unwrap_or("").trim_matches('"').to_string()))
            })
            .collect();
        rows.push((name, parsed));
    }
    let mut csv = String::from("student,exercise,status,message\n");
    let mut html = String::from("<!doctype html><meta charset=\"utf-8\"><title>cesta: grades</title><style>td,th{padding:2px 6px;border:1px solid #ccc}.passing{background:#cfc}.failing{background:#fcc}</style><h1>Grades</h1><table><tr><th>student</th>");
    for e in &EXERCISES {
        html += &format!("<th>{}</th>", e.id);
    }
    html += "<th>passing</th></tr>";
    for (name, results) in &rows {
        html += &format!("<tr><td>{}</td>", escape(name));
        let mut passing = 0;
        for e in &EXERCISES {
            let (status, message) = results.iter().find(|(id, ..)| id == e.id).map_or(("missing".to_string(), String::new()), |(_, s, m)| (s.clone(), m.clone()));
            passing += usize::from(status == "passing");
            csv += &format!("{name},{},{status},\"{}\"\n", e.id, message.replace('"', "'"));
            html += &format!("<td class=\"{}\" title=\"{}\">{}</td>", status.replace(' ', "-"), escape(&message), escape(&status));
        }
        html += &format!("<td>{passing} / {}</td></tr>", EXERCISES.len());
    }
    html += "</table>\n";
    for (file, text) in [("grades.csv", &csv), ("grades.html", &html)] {
        if let Err(e) = std::fs::write(dir.join(file), text) {
            eprintln!("error: cannot write {}: {e}", dir.join(file).display());
            return 1;
        }
    }
    println!("graded {} students: {} and {}", rows.len(), dir.join("grades.csv").display(), dir.join("grades.html").display());
    0
}

/// One student's grades: their name, and (exercise, status, message) for each exercise.
type Graded = (String, Vec<(String, String, String)>);

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Switches on the exercises of `--student` (comma-separated ids, or `all`).
///
/// # Errors
/// An unknown id.
pub fn switch_on(list: &str) -> Result<(), String> {
    for id in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        if id == "all" {
            for i in 0..crate::exercises::IDS.len() {
                crate::exercises::switch(i, true);
            }
            continue;
        }
        let i = crate::exercises::index(id).ok_or_else(|| format!("--student {id}: no such exercise; they are {}", crate::exercises::IDS.join(", ")))?;
        crate::exercises::switch(i, true);
    }
    Ok(())
}
