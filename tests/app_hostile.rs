//! The hostile-input corpus (issue 21): scene files, meshes, MTL files and command lines as a
//! careful attacker or a careless classmate would write them, generated from one small good scene,
//! class by class (the numbers are the issue's). Every case runs the `cesta` binary in a scratch
//! folder under an address-space limit ([`MEMORY_LIMIT`]) and a time limit ([`TIME_LIMIT`]) and
//! must end with exit code 2 and a message naming the culprit (the option and its value, or the
//! file, line and field), never a panic, an abort, a hang, a file written beside the target, or
//! a line of a file outside the scene's folder.
//!
//! Unix only (FIFOs, `/dev/zero`, `setrlimit`).
#![cfg(unix)]

mod common;

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The address space each run may map: enough for any render of the corpus's good scene, far
/// too little for what the hostile cases ask (a 16384² film alone is 14 GB).
const MEMORY_LIMIT: u64 = 1536 << 20;

/// Each case must end within this (a refusal takes milliseconds; a hang or a runaway read does not).
const TIME_LIMIT: Duration = Duration::from_secs(30);

/// The contents of a file outside the scene's folder, which no message may show.
const SECRET: &str = "SECRET-7f3a-do-not-print";

/// The good scene every case mutates: a floor and a sphere of the scene file, a triangle from an
/// OBJ with its MTL, a point light.
const BASE: &str = r#"[camera]
position = [0.0, -3.0, 0.5]
forward = [0.0, 1.0, 0.0]
up = [0.0, 0.0, 1.0]
fov = 45.0
resolution = [16, 16]

[materials.white]
type = "diffuse"
albedo = [0.5, 0.5, 0.5]

[[objects]]
type = "triangles"
material = "white"
positions = [[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]]
indices = [[0, 1, 2], [0, 2, 3]]

[[objects]]
type = "sphere"
centre = [0.0, 0.0, 0.5]
radius = 0.4
material = "white"

[[objects]]
type = "obj"
file = "mesh.obj"

[[lights]]
type = "point"
position = [0.0, 0.0, 2.0]
intensity = [5.0, 5.0, 5.0]
"#;

const OBJ: &str = "mtllib mesh.mtl\no tri\nv -1 1 0\nv 1 1 0\nv 0 1 1\nusemtl paint\nf 1 2 3\n";
const MTL: &str = "newmtl paint\nKd 0.5 0.4 0.3\nillum 1\n";

/// One case: the arguments (`{dir}` is the scratch folder), and what the message must contain.
struct Case {
    class: u32,
    args: Vec<String>,
    says: Vec<String>,
}

/// The scratch folder: `scene/` holds the base scene, its mesh and the variants; a secret lies
/// beside it.
fn fixture(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-hostile-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = dir.join("scene");
    std::fs::create_dir_all(scene.join("folder.obj")).unwrap();
    std::fs::write(dir.join("secret.txt"), format!("o {SECRET}\nv 0 0 0\n")).unwrap();
    std::fs::write(dir.join("secret.mtl"), format!("newmtl {SECRET}\nKd nan 0 0\n")).unwrap();
    std::fs::write(scene.join("base.toml"), BASE).unwrap();
    std::fs::write(scene.join("mesh.obj"), OBJ).unwrap();
    std::fs::write(scene.join("mesh.mtl"), MTL).unwrap();
    for fifo in ["fifo.toml", "fifo.obj", "fifo.mtl", "fifo.exr"] {
        let path = std::ffi::CString::new(scene.join(fifo).into_os_string().into_encoded_bytes()).unwrap();
        // SAFETY: mkfifo reads the NUL-terminated path it is given.
        assert_eq!(unsafe { libc::mkfifo(path.as_ptr(), 0o644) }, 0, "mkfifo {fifo}");
    }
    // A scene file larger than the loader reads (sparse: no disk is used).
    std::fs::File::create(scene.join("huge.toml")).unwrap().set_len(300 << 20).unwrap();
    dir
}

/// Writes `scene/NAME` as the base scene with `from` replaced by `to` (once; `from` must occur).
fn variant(dir: &Path, name: &str, from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{name}: `{from}` is not in the base scene");
    std::fs::write(dir.join("scene").join(name), BASE.replacen(from, to, 1)).unwrap();
    format!("scene/{name}")
}

/// Writes `scene/NAME.obj` (naming `NAME.mtl`) and `scene/NAME.mtl` with `mtl`, and a scene using
/// them; returns the scene's path.
fn mtl_variant(dir: &Path, name: &str, mtl: &str) -> String {
    let scene = dir.join("scene");
    std::fs::write(scene.join(format!("{name}.obj")), OBJ.replace("mesh.mtl", &format!("{name}.mtl"))).unwrap();
    std::fs::write(scene.join(format!("{name}.mtl")), mtl).unwrap();
    variant(dir, &format!("{name}.toml"), "file = \"mesh.obj\"", &format!("file = \"{name}.obj\""))
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap_or_else(|| panic!("`{needle}` not found")) + 1
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| (*s).to_string()).collect()
}

/// `cesta render SCENE -q --out {dir}/out.png` with `extra`.
fn render(scene: &str, extra: &[&str]) -> Vec<String> {
    let mut a = strings(&["render", scene, "-q", "--out", "out.png", "--spp", "1"]);
    a.extend(strings(extra));
    a
}

fn case(class: u32, args: Vec<String>, says: &[&str]) -> Case {
    Case { class, args, says: strings(says) }
}

fn corpus(dir: &Path) -> Vec<Case> {
    let cb = "scene/base.toml";
    let mut c = Vec::new();

    // 1. Numbers converted without a check (a panic before).
    for cmd in ["render", "montage", "reference", "bench"] {
        let mut a = strings(&[cmd]);
        if cmd == "bench" {
            a.extend(strings(&["--scenes", cb, "--algos", "pt", "--out", "bench-out"]));
        } else {
            a.push(cb.into());
        }
        a.extend(strings(&["--time", "1e20"]));
        c.push(case(1, a, &["--time", "1e20", "at most"]));
    }
    c.push(case(1, strings(&["render", cb, "--time", "inf"]), &["--time", "inf"]));
    c.push(case(1, strings(&["bench", "--scenes", cb, "--reference-time", "1e300"]), &["--reference-time", "1e300"]));
    c.push(case(1, render(cb, &["--max-length", "4294967295"]), &["--max-length 4294967295", "at most"]));
    c.push(case(1, render(cb, &["--resolution", "4294967296x1"]), &["--resolution", "4294967296x1"]));
    c.push(case(1, strings(&["diagram", cb, "--kind", "paths", "--pixel", "4294967295,4294967295", "--out", "d.png"]), &["--pixel", "outside"]));
    c.push(case(1, strings(&["montage", cb, "--algos", "pt", "--spp", "1", "--crop", "4294967295,0,1,1"]), &["--crop 4294967295,0,1,1"]));
    c.push(case(1, strings(&["render", cb, "--seed", "18446744073709551616"]), &["--seed", "18446744073709551616"]));

    // 2. Special files and files that are not what they claim.
    c.push(case(2, render("/dev/zero", &[]), &["/dev/zero", "not a regular file"]));
    c.push(case(2, render("scene/fifo.toml", &[]), &["fifo.toml", "not a regular file"]));
    c.push(case(2, render("scene", &[]), &["scene", "a folder, not a file"]));
    c.push(case(2, render("scene/huge.toml", &[]), &["huge.toml", "314572800 bytes, more than"]));
    let fifo_obj = variant(dir, "fifo-obj.toml", "file = \"mesh.obj\"", "file = \"fifo.obj\"");
    c.push(case(2, render(&fifo_obj, &[]), &["fifo-obj.toml:", "objects[2].file", "fifo.obj", "not a regular file"]));
    std::fs::write(dir.join("scene/fifo-mtl.obj"), OBJ.replace("mesh.mtl", "fifo.mtl")).unwrap();
    let fifo_mtl = variant(dir, "fifo-mtl.toml", "file = \"mesh.obj\"", "file = \"fifo-mtl.obj\"");
    c.push(case(2, render(&fifo_mtl, &[]), &["objects[2].file", "fifo.mtl", "not a regular file"]));
    let folder = variant(dir, "folder.toml", "file = \"mesh.obj\"", "file = \"folder.obj\"");
    c.push(case(2, render(&folder, &[]), &["objects[2].file", "folder.obj", "a folder, not a file"]));
    std::fs::write(dir.join("scene/words.obj"), "These are words,\nnot a mesh.\n").unwrap();
    let words = variant(dir, "words.toml", "file = \"mesh.obj\"", "file = \"words.obj\"\nmaterial = \"white\"");
    c.push(case(2, render(&words, &[]), &["objects[2].file", "words.obj", "holds no faces"]));
    let zero = variant(dir, "zero-obj.toml", "file = \"mesh.obj\"", "file = \"/dev/zero\"\nmaterial = \"white\"");
    c.push(case(2, render(&zero, &["--allow-outside-meshes"]), &["objects[2].file", "/dev/zero", "not a regular file"]));
    std::fs::write(dir.join("scene/zero-mtl.obj"), OBJ.replace("mesh.mtl", "/dev/zero")).unwrap();
    let zero_mtl = variant(dir, "zero-mtl.toml", "file = \"mesh.obj\"", "file = \"zero-mtl.obj\"");
    c.push(case(2, render(&zero_mtl, &["--allow-outside-meshes"]), &["objects[2].file", "/dev/zero", "not a regular file"]));
    std::fs::write(dir.join("scene/spam.obj"), "mtllib mesh.mtl\n".repeat(100) + OBJ).unwrap();
    let spam = variant(dir, "spam.toml", "file = \"mesh.obj\"", "file = \"spam.obj\"");
    c.push(case(2, render(&spam, &[]), &["spam.obj", "more than 64 MTL files"]));
    c.push(case(2, strings(&["compare", "scene/fifo.exr", "/dev/zero"]), &["fifo.exr", "not a regular file"]));
    c.push(case(2, strings(&["montage", cb, "--algos", "pt", "--spp", "1", "--reference", "scene/fifo.exr"]), &["--reference", "fifo.exr", "not a regular file"]));

    // 3. Requests that cannot fit, counts and threads without bound.
    c.push(case(3, render(cb, &["--resolution", "16384x16384"]), &["needs about", "16384×16384", "can be allocated"]));
    c.push(case(3, render(cb, &["--algo", "vcm", "--resolution", "8192x8192"]), &["needs about", "vcm", "can be allocated"]));
    c.push(case(3, render(cb, &["--algo", "pm", "--photons", "16777216", "--resolution", "4096x4096"]), &["needs about", "pm", "can be allocated"]));
    c.push(case(3, strings(&["montage", cb, "--algos", "ppm", "--spp", "1", "--resolution", "12000x12000"]), &["needs about", "can be allocated"]));
    c.push(case(3, strings(&["montage", cb, "--algos", "pt,ppm", "--spp", "1", "--resolution", "16384x16384"]), &["the figure would be", "32776×16464"]));
    c.push(case(3, strings(&["techniques", cb, "--spp", "1", "--resolution", "16384x16384"]), &["the figure would be"]));
    c.push(case(3, render(cb, &["--threads", "1000000"]), &["--threads", "1000000", "256"]));
    c.push(case(3, render(cb, &["--algo", "pm", "--photons", "4294967295"]), &["--photons 4294967295", "at most 16777216"]));
    c.push(case(3, render(cb, &["--algo", "pm", "--caustic-photons", "99999999"]), &["--caustic-photons 99999999"]));
    c.push(case(3, render(cb, &["--algo", "ppm", "--light-paths", "4294967295"]), &["--light-paths 4294967295"]));
    c.push(case(3, render(cb, &["--algo", "lt", "--light-paths", "99999999999"]), &["--light-paths 99999999999"]));
    c.push(case(3, render(cb, &["--algo", "pm", "--gather-rays", "4294967295"]), &["--gather-rays 4294967295"]));
    c.push(case(3, render(cb, &["--algo", "pm", "--k", "99999999"]), &["--k 99999999"]));
    c.push(case(3, strings(&["diagram", cb, "--kind", "photons", "--photons", "4294967295", "--out", "d.png"]), &["--photons", "4294967295"]));

    // 4. Numbers finite in f64 but not in f32, or too large or small to compute with.
    let cases4 = [
        ("f32-position.toml", "position = [0.0, -3.0, 0.5]", "position = [1e40, -3.0, 0.5]", vec!["camera.position[0]", "1e40", "32-bit"]),
        ("f32-radius.toml", "radius = 0.4", "radius = 1e-50", vec!["objects[1].radius", "1e-50", "32-bit"]),
        ("tiny-radius.toml", "radius = 0.4", "radius = 1e-20", vec!["objects[1].radius", "1e-20"]),
        ("f32-intensity.toml", "intensity = [5.0, 5.0, 5.0]", "intensity = [5.0, 1e300, 5.0]", vec!["lights[0].intensity[1]", "1e300"]),
        ("huge-intensity.toml", "intensity = [5.0, 5.0, 5.0]", "intensity = [5.0, 1e30, 5.0]", vec!["lights[0].intensity", "1e15"]),
        ("far-light.toml", "position = [0.0, 0.0, 2.0]", "position = [0.0, 0.0, 1e20]", vec!["lights[0].position", "1e20"]),
        ("big-sphere.toml", "radius = 0.4", "radius = 5e9", vec!["objects[1].radius", "5e9"]),
        ("f32-emission.toml", "radius = 0.4", "radius = 0.4\nemission = [1e39, 0, 0]", vec!["objects[1].emission[0]", "1e39"]),
        ("tiny-scale.toml", "file = \"mesh.obj\"", "file = \"mesh.obj\"\nscale = 1e-30", vec!["objects[2].scale", "1e-30"]),
        ("far-translate.toml", "file = \"mesh.obj\"", "file = \"mesh.obj\"\ntranslate = [1e16, 0, 0]", vec!["objects[2].translate", "1e16"]),
        ("big-scale.toml", "file = \"mesh.obj\"", "file = \"mesh.obj\"\nscale = 2e9", vec!["objects[2].scale", "2e9"]),
        ("far-vertex.toml", "[2, 2, 0], [-2, 2, 0]]", "[2, 2, 0], [-2, 2, 3e38]]", vec!["objects[0].positions[3]", "3e38"]),
    ];
    for (name, from, to, says) in cases4 {
        let scene = variant(dir, name, from, to);
        let line = line_of(&BASE.replacen(from, to, 1), to.lines().last().unwrap_or(to));
        let loc = format!("{name}:{line}:");
        let mut s = says.clone();
        s.push(&loc);
        c.push(case(4, render(&scene, &[]), &s));
    }

    // 5. Errors inside the 30th of 40 entries are located there, not at the first entry.
    let many: String = (0..40).map(|i| format!("[[objects]]\ntype = \"sphere\"\ncentre = [{}, 3.0, 0.5]\nradius = 0.1\nmaterial = \"white\"\n\n", i as f32 * 0.1)).collect();
    let many_base = BASE.replacen("[[lights]]", &format!("{many}[[lights]]"), 1);
    let mark = "centre = [3, 3.0, 0.5]\nradius = 0.1";
    assert!(many_base.contains(mark));
    let cases5 = [
        ("entry-type.toml", "radius = \"big\"", vec!["objects[33].radius", "invalid type"]),
        ("entry-unknown.toml", "radiuss = 0.1", vec!["objects[33].radiuss", "unknown field", "a sphere object's fields"]),
        ("entry-foreign.toml", "radius = 0.1\nfile = \"other.obj\"", vec!["objects[33].file", "not a field of a sphere"]),
        ("entry-length.toml", "radius = 0.1\nemission = [1, 2, 3, 4]", vec!["objects[33].emission", "4 values where 3"]),
    ];
    for (name, to, says) in cases5 {
        let text = many_base.replacen(mark, &format!("centre = [3, 3.0, 0.5]\n{to}"), 1);
        std::fs::write(dir.join("scene").join(name), &text).unwrap();
        let line = line_of(&text, to.lines().last().unwrap_or(to));
        let loc = format!("{name}:{line}:");
        let mut s = says.clone();
        s.push(&loc);
        c.push(case(5, render(&format!("scene/{name}"), &[]), &s));
    }
    let missing = many_base.replacen(mark, "centre = [3, 3.0, 0.5]", 1);
    std::fs::write(dir.join("scene/entry-missing.toml"), &missing).unwrap();
    let header = missing.match_indices("[[objects]]").nth(33).map(|(at, _)| missing[..at].lines().count() + 1).unwrap();
    c.push(case(5, render("scene/entry-missing.toml", &[]), &["objects[33]", "missing field `radius`", &format!("entry-missing.toml:{header}:")]));
    let lights = BASE.replacen("[[lights]]", "[[lights]]\ntype = \"point\"\nposition = [0, 0, 1]\nintensity = [1, 1, 1]\n\n[[lights]]", 1).replacen("intensity = [5.0, 5.0, 5.0]", "intensity = [5.0, 5.0]", 1);
    std::fs::write(dir.join("scene/light-length.toml"), &lights).unwrap();
    c.push(case(5, render("scene/light-length.toml", &[]), &["lights[1].intensity", &format!("light-length.toml:{}:", line_of(&lights, "[5.0, 5.0]"))]));
    let material = variant(dir, "material-type.toml", "albedo = [0.5, 0.5, 0.5]", "albedo = [0.5, 0.5, 0.5]\nexponent = 3");
    c.push(case(5, render(&material, &[]), &["materials.white.exponent", "not a field of a diffuse material"]));
    let mut bytes = BASE.replacen("fov = 45.0", "fov = 45.0 # caf\u{e9}", 1).into_bytes();
    let at = bytes.iter().position(|&b| b == 0xc3).unwrap();
    bytes[at] = 0xff;
    std::fs::write(dir.join("scene/latin1.toml"), &bytes).unwrap();
    c.push(case(5, render("scene/latin1.toml", &[]), &[&format!("latin1.toml:{}:", line_of(BASE, "fov")), "camera.fov", "not UTF-8", "0xff"]));

    // 6. Messages that name the option and its value, the file and the field.
    c.push(case(6, render(cb, &["--algo", "pm", "--k", "0"]), &["--k 0"]));
    c.push(case(6, render(cb, &["--algo", "vcm", "--merge-radius", "abc"]), &["--merge-radius abc", "not a number"]));
    c.push(case(6, render(cb, &["--algo", "ppm", "--max-radius=-1"]), &["--max-radius -1"]));
    c.push(case(6, render(cb, &["--algo", "pm-direct", "--cone", "0.5"]), &["--cone 0.5"]));
    c.push(case(6, strings(&["diagram", cb, "--kind", "photons", "--photons", "0", "--out", "d.png"]), &["--photons", "'0'"]));
    let dark = variant(dir, "dark.toml", "[[lights]]\ntype = \"point\"\nposition = [0.0, 0.0, 2.0]\nintensity = [5.0, 5.0, 5.0]\n", "");
    c.push(case(6, render(&dark, &[]), &["dark.toml", "no light"]));
    c.push(case(6, strings(&["diagram", &dark, "--kind", "paths", "--out", "d.png"]), &["dark.toml", "no light"]));

    // 7. Values that were quietly replaced by others.
    c.push(case(7, strings(&["render", cb, "--spp", "0"]), &["--spp", "'0'", "at least 1"]));
    c.push(case(7, strings(&["montage", cb, "--spp", "0"]), &["--spp", "'0'"]));
    c.push(case(7, render(cb, &["--algo", "lt", "--light-paths", "0"]), &["--light-paths 0"]));
    c.push(case(7, render(cb, &["--algo", "ppm", "--light-paths", "0"]), &["--light-paths 0"]));
    c.push(case(7, strings(&["diagram", cb, "--kind", "paths", "--size", "0", "--out", "d.png"]), &["--size", "'0'", "160..=4096"]));
    c.push(case(7, strings(&["diagram", cb, "--kind", "paths", "--out", "d.exr"]), &["--out", "d.exr", ".png"]));
    c.push(case(7, strings(&["montage", cb, "--algos", "pt", "--spp", "1", "--columns", "0"]), &["--columns", "'0'"]));
    c.push(case(7, render(cb, &["--algo", "bdpt", "--technique", "4294967295,2"]), &["--technique 4294967295,2"]));
    let long_up = variant(dir, "long-up.toml", "up = [0.0, 0.0, 1.0]", "up = [0, 0, 1, 1, 1]");
    c.push(case(7, render(&long_up, &[]), &["camera.up", "5 values where 3", "long-up.toml:4:"]));
    let short_res = variant(dir, "short-resolution.toml", "resolution = [16, 16]", "resolution = [16]");
    c.push(case(7, render(&short_res, &[]), &["camera.resolution", "1 values where 2"]));

    // 8. MTL values checked as strictly as the scene file's, with the MTL's line and field.
    let cases8 = [
        ("mtl-nan", "newmtl paint\nKd nan 0.4 0.3\n", 2, "paint.Kd"),
        ("mtl-emission", "newmtl paint\nKd 0.5 0.4 0.3\nKe 1e30 0 0\n", 3, "paint.Ke"),
        ("mtl-negative", "newmtl paint\nKd 0.5 -0.4 0.3\n", 2, "paint.Kd"),
        ("mtl-bright", "newmtl paint\nKd 0.5 0.4 1.3\n", 2, "paint.Kd"),
        ("mtl-shininess", "newmtl paint\nKd 0.5 0.4 0.3\nNs -1\n", 3, "paint.Ns"),
        ("mtl-ior", "newmtl paint\nNi 0\nillum 7\n", 2, "paint.Ni"),
        ("mtl-ior-dissolve", "newmtl paint\nKd 0.5 0.4 0.3\nNi 0\nd 0.5\n", 3, "paint.Ni"),
        ("mtl-dissolve", "newmtl paint\nKd 0.5 0.4 0.3\nd 2\n", 3, "paint.d"),
        ("mtl-illum", "newmtl paint\nKd 0.5 0.4 0.3\nillum 99\n", 3, "paint.illum"),
        ("mtl-energy", "newmtl paint\nKd 0.8 0.4 0.3\nKs 0.5 0.5 0.5\nNs 20\n", 3, "paint.Ks"),
        ("mtl-short", "newmtl paint\nKd 0.5 0.4\n", 2, "paint.Kd"),
    ];
    for (name, mtl, line, field) in cases8 {
        let scene = mtl_variant(dir, name, mtl);
        c.push(case(8, render(&scene, &[]), &[&format!("{name}.mtl:{line}:"), field]));
    }

    // 9. Radii that cannot work.
    for (algo, option, value) in [("bpm", "--merge-radius", "1e-25"), ("vcm", "--merge-radius", "1e-7"), ("vcm", "--merge-radius", "1e6"), ("pm", "--max-radius", "1e-30"), ("ppm", "--max-radius", "1e-9"), ("pm-direct", "--max-radius", "1e39")] {
        c.push(case(9, render(cb, &["--algo", algo, option, value]), &[&format!("{option} {value}")]));
    }
    // A merging radius of the whole scene, allowed, in a diagram: every camera vertex of the 64
    // pixels it looks at merges with every light vertex (the recorder grew by gigabytes).
    let cornell = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml");
    let cornell = cornell.to_str().unwrap();
    c.push(case(9, strings(&["diagram", cornell, "--kind", "vcm", "--merge-radius", "1", "--out", "merges.png"]), &["more than 1048576 events", "give a smaller --merge-radius"]));

    // 10. Files outside the scene's folder are not read, nor shown.
    let outside = variant(dir, "outside.toml", "file = \"mesh.obj\"", "file = \"../secret.txt\"\nmaterial = \"white\"");
    c.push(case(10, render(&outside, &[]), &["objects[2].file", "secret.txt", "outside the scene's folder", "--allow-outside-meshes"]));
    c.push(case(10, strings(&["info", &outside]), &["outside the scene's folder"]));
    std::fs::write(dir.join("scene/sneaky.obj"), OBJ.replace("mesh.mtl", "../secret.mtl")).unwrap();
    let sneaky = variant(dir, "sneaky.toml", "file = \"mesh.obj\"", "file = \"sneaky.obj\"");
    c.push(case(10, render(&sneaky, &[]), &["secret.mtl", "outside the scene's folder"]));
    let absolute = variant(dir, "absolute.toml", "file = \"mesh.obj\"", &format!("file = \"{}\"\nmaterial = \"white\"", dir.join("secret.txt").display()));
    c.push(case(10, render(&absolute, &[]), &["secret.txt", "outside the scene's folder"]));
    std::os::unix::fs::symlink(dir.join("secret.txt"), dir.join("scene/link.obj")).unwrap();
    let link = variant(dir, "link.toml", "file = \"mesh.obj\"", "file = \"link.obj\"\nmaterial = \"white\"");
    c.push(case(10, render(&link, &[]), &["link.obj", "outside the scene's folder"]));
    c
}

/// Runs `cesta ARGS` in `dir` under the limits; returns the exit code (`None`: killed by a
/// signal), stderr and the time taken. Fails on a timeout.
fn run_limited(dir: &Path, args: &[String]) -> (Option<i32>, String, Duration) {
    let err_file = dir.join("stderr.txt");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_cesta"));
    cmd.args(args).current_dir(dir).stdin(Stdio::null()).stdout(Stdio::null()).stderr(std::fs::File::create(&err_file).unwrap());
    // SAFETY: setrlimit is async-signal-safe and touches nothing of the parent.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit { rlim_cur: MEMORY_LIMIT as libc::rlim_t, rlim_max: MEMORY_LIMIT as libc::rlim_t };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let start = Instant::now();
    let mut child = cmd.spawn().unwrap();
    assert!(common::wait_at_most(&mut child, TIME_LIMIT), "`cesta {}` did not end within {TIME_LIMIT:?}", args.join(" "));
    let status = child.wait().unwrap();
    (status.code(), std::fs::read_to_string(&err_file).unwrap_or_default(), start.elapsed())
}

/// Files a run must not leave in the scratch folder (temporary files of writes).
fn leftovers(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for sub in [dir.to_path_buf(), dir.join("scene")] {
        for e in std::fs::read_dir(&sub).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.contains(".partial") {
                out.push(name);
            }
        }
    }
    out
}

#[test]
fn every_hostile_input_is_refused_with_exit_code_2_and_a_message_naming_the_culprit() {
    let dir = fixture("corpus");
    // The limits leave room for what the corpus's good scene needs: it renders, with every
    // algorithm that reads a file.
    for (algo, extra) in [("pt", &[][..]), ("vcm", &[]), ("pm", &["--photons", "2000"]), ("ppm", &["--photons", "2000"])] {
        let mut args = render("scene/base.toml", &["--algo", algo]);
        args.extend(strings(extra));
        let (code, err, _) = run_limited(&dir, &args);
        assert_eq!(code, Some(0), "the good scene with {algo} under the limits: {err}");
    }
    // Inputs the checks must go on accepting: an MTL that is missing where `material` overrides
    // it, `Ni 0` on a material that does not refract, the largest allowed radius fraction.
    std::fs::write(dir.join("scene/no-mtl.obj"), OBJ.replace("mesh.mtl", "missing.mtl")).unwrap();
    let no_mtl = variant(&dir, "no-mtl.toml", "file = \"mesh.obj\"", "file = \"no-mtl.obj\"\nmaterial = \"white\"");
    let ni0 = mtl_variant(&dir, "ni0", "newmtl paint\nKd 0.5 0.4 0.3\nNi 0\nillum 2\n");
    // And a crop of one pixel's width, enlarged at most to 4096 pixels a side (it asked for a
    // figure of 4·10⁹ pixels, and overflowed).
    let thin = strings(&["montage", "scene/base.toml", "--algos", "pt", "--spp", "1", "--resolution", "1x4096", "--crop", "0,0,1,4096", "-q"]);
    for args in [render(&no_mtl, &[]), render(&ni0, &[]), render("scene/base.toml", &["--algo", "vcm", "--merge-radius", "10"]), thin] {
        let (code, err, _) = run_limited(&dir, &args);
        assert_eq!(code, Some(0), "`cesta {}` must work: {err}", args.join(" "));
    }
    let cases = corpus(&dir);
    let mut failures = Vec::new();
    let mut per_class = [0usize; 11];
    let mut slowest = Duration::ZERO;
    for case in &cases {
        let (code, err, took) = run_limited(&dir, &case.args);
        slowest = slowest.max(took);
        per_class[case.class as usize] += 1;
        let shown = format!("class {}: `cesta {}`", case.class, case.args.join(" "));
        let mut wrong = Vec::new();
        if code != Some(2) {
            wrong.push(format!("exit code {code:?}, not 2"));
        }
        if err.contains("panicked") || err.contains("memory allocation") {
            wrong.push("panicked or aborted".to_string());
        }
        if err.contains(SECRET) {
            wrong.push("showed a line of a file outside the scene's folder".to_string());
        }
        for s in &case.says {
            if !err.contains(s.as_str()) {
                wrong.push(format!("does not say `{s}`"));
            }
        }
        let left = leftovers(&dir);
        if !left.is_empty() {
            wrong.push(format!("left {left:?}"));
        }
        if !wrong.is_empty() {
            failures.push(format!("{shown}: {}\n    stderr: {}", wrong.join("; "), err.trim().replace('\n', "\n            ")));
        }
    }
    eprintln!("{} hostile cases (per class 1-10: {:?}), slowest {slowest:?}", cases.len(), &per_class[1..]);
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
    assert!(per_class[1..].iter().all(|&n| n >= 3), "every class needs several cases: {per_class:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A SIGTERM during a render ends it like Ctrl-C: the iterations done are written (exit code
/// 130), and no temporary file is left beside the image.
#[test]
fn sigterm_keeps_the_work_and_leaves_no_temporary_file() {
    let dir = fixture("sigterm").join("sigterm");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml");
    let mut command = Command::new(env!("CARGO_BIN_EXE_cesta"));
    command.arg("render").arg(&scene).args(["--spp", "1000000", "--resolution", "32x32", "-q", "--out", "kept.exr"]).current_dir(&dir).stderr(Stdio::piped());
    common::default_signal(&mut command, libc::SIGTERM);
    let mut child = command.spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: kill sends a signal to the child this test started.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) }, 0);
    assert!(common::wait_at_most(&mut child, TIME_LIMIT), "the render did not stop on SIGTERM");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted, the iterations done were kept"), "{err}");
    let image = cesta::film::Image::load(&dir.join("kept.exr")).unwrap();
    assert!(image.pixels.iter().any(|p| p.max_element() > 0.0), "the kept image is black");
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["kept.exr"], "files left: {names:?}");
}
