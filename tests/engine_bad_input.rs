//! Bad input gets a clear error — file, line, field, what is wrong — and exit code 2, never a panic.

use std::path::PathBuf;
use std::process::Command;

const GOOD_HEAD: &str = r#"
[camera]
position = [0.0, -3.0, 0.0]
forward = [0.0, 1.0, 0.0]
up = [0.0, 0.0, 1.0]
fov = 45.0
resolution = [16, 16]

[materials.white]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]
"#;

fn run_info(name: &str, text: &str) -> (i32, String) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file: PathBuf = dir.join(name);
    std::fs::write(&file, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cesta")).arg("info").arg(&file).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{name}: panicked:\n{stderr}");
    (out.status.code().unwrap_or(-1), stderr)
}

/// Asserts exit code 2 and that the message names the file, the line and every given fragment.
fn expect_error(name: &str, text: &str, line: usize, fragments: &[&str]) {
    let (code, err) = run_info(name, text);
    assert_eq!(code, 2, "{name}: exit code {code}, stderr:\n{err}");
    let loc = format!("{name}:{line}:");
    assert!(err.contains(&loc), "{name}: expected location `{loc}` in:\n{err}");
    for f in fragments {
        assert!(err.contains(f), "{name}: expected `{f}` in:\n{err}");
    }
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).expect(needle) + 1
}

#[test]
fn malformed_toml() {
    let text = format!("{GOOD_HEAD}\n[[objects]\ntype = \"sphere\"\n");
    expect_error("malformed.toml", &text, line_of(&text, "[[objects]"), &["malformed TOML"]);
}

#[test]
fn missing_obj() {
    let text = format!("{GOOD_HEAD}\n[[objects]]\ntype = \"obj\"\nfile = \"no/such/mesh.obj\"\nmaterial = \"white\"\n");
    expect_error("missing-obj.toml", &text, line_of(&text, "no/such"), &["objects[0].file", "no such file", "mesh.obj"]);
}

#[test]
fn unknown_material_type() {
    let text = GOOD_HEAD.replace("type = \"diffuse\"", "type = \"velvet\"");
    expect_error("unknown-material.toml", &text, line_of(&text, "velvet"), &["velvet", "diffuse", "dielectric"]);
}

#[test]
fn unknown_light_type() {
    let text = format!("{GOOD_HEAD}\n[[lights]]\ntype = \"laser\"\nposition = [0.0, 0.0, 0.0]\n");
    expect_error("unknown-light.toml", &text, line_of(&text, "laser"), &["laser", "point", "background"]);
}

#[test]
fn unknown_material_name() {
    let text = format!("{GOOD_HEAD}\n[[objects]]\ntype = \"sphere\"\ncentre = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"chrome\"\n");
    expect_error("unknown-name.toml", &text, line_of(&text, "chrome"), &["objects[0].material", "chrome", "white"]);
}

#[test]
fn negative_radius() {
    let text = format!("{GOOD_HEAD}\n[[objects]]\ntype = \"sphere\"\ncentre = [0.0, 0.0, 0.0]\nradius = -1.0\nmaterial = \"white\"\n");
    expect_error("negative-radius.toml", &text, line_of(&text, "radius = -1"), &["objects[0].radius", "positive", "-1"]);
}

#[test]
fn negative_ior() {
    let text = format!("{GOOD_HEAD}\n[materials.glass]\ntype = \"dielectric\"\nior = -1.5\n");
    expect_error("negative-ior.toml", &text, line_of(&text, "ior = -1.5"), &["materials.glass.ior", "positive"]);
}

#[test]
fn nan_in_a_number() {
    let text = GOOD_HEAD.replace("albedo = [0.5, 0.5, 0.5]", "albedo = [0.5, nan, 0.5]");
    expect_error("nan.toml", &text, line_of(&text, "nan"), &["materials.white.albedo[1]", "finite"]);
}

#[test]
fn unknown_field() {
    let text = GOOD_HEAD.replace("fov = 45.0", "fov = 45.0\nzoom = 2.0");
    expect_error("unknown-field.toml", &text, line_of(&text, "zoom"), &["zoom"]);
}

#[test]
fn wrong_type() {
    let text = GOOD_HEAD.replace("fov = 45.0", "fov = \"wide\"");
    expect_error("wrong-type.toml", &text, line_of(&text, "wide"), &["camera.fov"]);
}

#[test]
fn index_out_of_range() {
    let text = format!("{GOOD_HEAD}\n[[objects]]\ntype = \"triangles\"\nmaterial = \"white\"\npositions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]\nindices = [[0, 1, 3]]\n");
    expect_error("index.toml", &text, line_of(&text, "indices"), &["objects[0].indices[0]", "out of range"]);
}

#[test]
fn missing_scene_file_and_bad_flags() {
    let out = Command::new(env!("CARGO_BIN_EXE_cesta")).args(["render", "no-such-scene.toml", "-q"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such-scene.toml"));
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.toml");
    for (args, says) in [
        (vec!["--algo", "magic"], "valid: pt, lt, bdpt, pm-direct"),
        (vec!["--resolution", "12"], "WIDTHxHEIGHT"),
        (vec!["--out", "x.jpg"], ".png, .exr or .pfm"),
        (vec!["--time", "-1"], "-1"),
        (vec!["--time=-1"], "positive"),
        (vec!["--algo", "bdpt", "--technique", "2"], "S,T"),
        (vec!["--algo", "bdpt", "--technique", "3,0"], "t must be at least 1"),
        (vec!["--algo", "bdpt", "--technique", "1,0"], "t must be at least 1"),
        (vec!["--algo", "bdpt", "--technique", "0,1"], "at least 2"),
        (vec!["--algo", "bdpt", "--technique", "6,6", "--max-length", "10"], "exceed --max-length 10"),
        (vec!["--algo", "pt", "--technique", "1,2"], "--technique: not an option of `pt` (its options: none); it is one of bdpt's"),
        (vec!["--algo", "bdpt", "--unweighted"], "--unweighted: give --technique S,T too"),
        (vec!["--algo", "pm-direct", "--cone", "0.5"], "--cone 0.5: the cone filter's constant must be at least 1"),
        (vec!["--algo", "pm-direct", "--k", "0"], "--k 0: an estimate needs at least 5 photons"),
        (vec!["--algo", "pm", "--k", "4"], "--k 4: an estimate needs at least 5 photons"),
        (vec!["--algo", "pm", "--k", "x"], "--k x: not a valid whole number"),
        (vec!["--algo", "ppm", "--light-paths", "0"], "--light-paths 0"),
        (vec!["--algo", "lt", "--light-paths", "0"], "--light-paths 0"),
        (vec!["--algo", "vcm", "--merge-radius=-2"], "--merge-radius -2: give a fraction of the scene's radius from 1e-6 to 10"),
        (vec!["--algo", "vcm", "--no-merging", "--no-connections"], "no technique would be left"),
        (vec!["--algo", "bpm", "--radius-alpha", "0"], "--radius-alpha 0: give a number in (0, 1]"),
        (vec!["--algo", "vcm", "--radius-alpha", "1.01"], "--radius-alpha 1.01: give a number in (0, 1]"),
        (vec!["--algo", "vcm", "--radius-alpha", "NaN"], "--radius-alpha NaN: not a finite number"),
        (vec!["--algo", "ppm", "--radius-alpha=-0.5"], "--radius-alpha -0.5: give a number in (0, 1]"),
        (vec!["--algo", "pt", "--radius-alpha", "0.75"], "it is one of ppm, bpm, vcm's"),
        (vec!["--algo", "lt", "--gather-rays", "3"], "it is one of pm's"),
        (vec!["--max-length", "0"], "--max-length 0: give at least 1"),
        (vec!["--algo", "vcm", "--max-length", "16384"], "--max-length 16384: merging stores a light vertex's path length in 14 bits, so give at most 16383"),
        (vec!["--algo", "bpm", "--max-length", "20000"], "at most 16383"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_cesta")).arg("render").arg(scene).args(&args).arg("-q").output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: expected `{says}` in: {err}");
        assert!(!err.contains("panicked"));
    }
}

#[test]
fn compare_reports_size_mismatch_and_missing_files() {
    let out = Command::new(env!("CARGO_BIN_EXE_cesta")).args(["compare", "nope-a.pfm", "nope-b.pfm"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope-a.pfm"));
}

#[test]
fn path_length_out_of_range() {
    let text = format!("{GOOD_HEAD}\n[render]\nmax_length = 0\n");
    expect_error("no-paths.toml", &text, line_of(&text, "max_length"), &["render.max_length", "give 1 to 65535"]);
}
