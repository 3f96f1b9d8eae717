//! Fuzzing the scene parser with mutated scene files: thousands of mutations of every shipped
//! scene (lines deleted, duplicated or swapped; numbers replaced by extreme, negative, non-finite
//! or non-numeric values; bytes inserted, deleted or flipped; the file cut short). The loader must
//! never panic; every rejection must name the file and, for errors inside the scene file, the line
//! and the field (for unparsable TOML, the table and key of the broken line). Seeds are fixed, so a failure is reproducible: the
//! message prints the mutated text.

mod common;
use cesta::load::load_str;
use cesta::rng::Rng;
use common::SHIPPED_SCENES;
use cesta::bsdf::Model;
use glam::Vec3A;
use std::path::{Path, PathBuf};

/// Every channel in [0, 1] (and finite).
fn in_unit(v: Vec3A) -> bool {
    v.is_finite() && v.min_element() >= 0.0 && v.max_element() <= 1.0
}

/// Replacement values for a number: the edges of what the format accepts and beyond.
const VALUES: [&str; 16] = ["0", "-1", "-0.0", "1e40", "-1e40", "1e-45", "nan", "inf", "-inf", "\"x\"", "[]", "[1, 2]", "true", "{}", "99999999999999999999", "0.5"];

fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let pick = |rng: &mut Rng, n: usize| ((rng.uniform() * n as f32) as usize).min(n.saturating_sub(1));
    match pick(rng, 8) {
        0 if !lines.is_empty() => {
            let i = pick(rng, lines.len());
            lines.remove(i);
        }
        1 if !lines.is_empty() => {
            let i = pick(rng, lines.len());
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        2 if lines.len() > 1 => {
            let (i, j) = (pick(rng, lines.len()), pick(rng, lines.len()));
            lines.swap(i, j);
        }
        3 | 4 => {
            // Replace one number (a run of digits, dots, signs and exponents) by a value.
            let joined = lines.join("\n");
            let starts: Vec<usize> = joined
                .char_indices()
                .filter(|(i, c)| c.is_ascii_digit() && (*i == 0 || !joined.as_bytes()[i - 1].is_ascii_alphanumeric()))
                .map(|(i, _)| i)
                .collect();
            if starts.is_empty() {
                return joined;
            }
            let s = starts[pick(rng, starts.len())];
            let e = joined[s..].find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+'))).map_or(joined.len(), |k| s + k);
            return format!("{}{}{}", &joined[..s], VALUES[pick(rng, VALUES.len())], &joined[e..]);
        }
        5 => {
            // A byte inserted, deleted or replaced (kept valid UTF-8 by working on ASCII only).
            let mut bytes: Vec<u8> = lines.join("\n").into_bytes();
            if bytes.is_empty() {
                return String::new();
            }
            let i = pick(rng, bytes.len());
            const BYTES: &[u8] = b"[]{}=,.\"'#\n -0a";
            let b = BYTES[pick(rng, BYTES.len())];
            match pick(rng, 3) {
                0 => bytes.insert(i, b),
                1 => {
                    bytes.remove(i);
                }
                _ => bytes[i] = b,
            }
            return String::from_utf8_lossy(&bytes).into_owned();
        }
        6 => {
            let joined = lines.join("\n");
            let mut cut = pick(rng, joined.len().max(1));
            while !joined.is_char_boundary(cut) {
                cut -= 1;
            }
            return joined[..cut].to_string();
        }
        _ => {
            // Change a key's name.
            let i = pick(rng, lines.len().max(1));
            if let Some(l) = lines.get_mut(i) {
                if let Some(eq) = l.find('=') {
                    *l = format!("mistyped_{}", &l[..eq].trim_start()) + &l[eq..];
                }
            }
        }
    }
    lines.join("\n")
}

#[test]
fn mutated_scene_files_never_panic_and_errors_name_file_line_and_field() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut rng = Rng::new(2026, 12);
    let (mut rejected, mut accepted) = (0usize, 0usize);
    for name in SHIPPED_SCENES.into_iter().chain(["furnace.toml"]) {
        let path = dir.join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        // The pool's meshes are large; its mutations are fewer to keep the test quick.
        let cases = if name == "pool-caustic.toml" { 60 } else { 500 };
        for case in 0..cases {
            let mut mutated = mutate(&text, &mut rng);
            if case % 3 == 0 {
                mutated = mutate(&mutated, &mut rng);
            }
            let result = std::panic::catch_unwind(|| load_str(&mutated, &path));
            let Ok(result) = result else {
                panic!("{name}, case {case}: the loader panicked on:\n{mutated}");
            };
            match result {
                Ok(_) => accepted += 1,
                Err(e) => {
                    rejected += 1;
                    let shown = e.to_string();
                    assert!(!e.message.is_empty(), "{name}, case {case}: empty message");
                    // Errors about the scene file carry its name and a line; errors about a
                    // mesh it names carry the mesh's path.
                    if e.file == path {
                        assert!(e.line.is_some(), "{name}, case {case}: no line in `{shown}` for:\n{mutated}");
                        assert!(!e.field.is_empty(), "{name}, case {case}: no field in `{shown}` for:\n{mutated}");
                        assert!(shown.starts_with(&path.display().to_string()), "{shown}");
                    } else {
                        assert!(e.file.starts_with(&dir), "{name}, case {case}: error names {}: {shown}", e.file.display());
                    }
                }
            }
        }
    }
    eprintln!("{rejected} mutated files rejected with located errors, {accepted} still valid");
    assert!(rejected > 1000, "too few rejections ({rejected}): the mutations are not testing anything");
}

/// The error for a value of the wrong type names the field (not only the line).
#[test]
fn a_wrong_value_names_its_field() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml");
    let text = std::fs::read_to_string(&path).unwrap().replacen("fov = 45.0", "fov = \"wide\"", 1);
    assert!(text.contains("\"wide\""), "the scene's fov line changed; update the test");
    let e = load_str(&text, &path).unwrap_err();
    assert!(e.line.is_some() && e.field.contains("fov"), "{e}");
}

/// A syntax error (no tree to walk) still names the field: the table above the line and the key
/// it assigns, with `[[objects]]` counted into an index.
#[test]
fn a_syntax_error_names_its_field() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let broken = text.replacen("fov = 45.0", "fov = 45.0.0", 1);
    let e = load_str(&broken, &path).unwrap_err();
    assert_eq!(e.field, "camera.fov", "{e}");
    // The third `[[objects]]` element's first key, with its value cut off.
    let third = text.match_indices("[[objects]]").nth(2).expect("the box has at least three objects").0;
    let line_start = third + text[third..].find('\n').unwrap() + 1;
    let key = text[line_start..].split('=').next().unwrap().trim().to_string();
    let eq = line_start + text[line_start..].find('=').unwrap();
    let broken = format!("{}= ]{}", &text[..eq], &text[eq + 1..]);
    let e = load_str(&broken, &path).unwrap_err();
    assert_eq!(e.field, format!("objects[2].{key}"), "{e}");
    assert!(e.to_string().contains(&format!("`objects[2].{key}`")), "{e}");
}

/// Mutations of a mesh's OBJ and MTL text (the same mutations as the scene files', on the pool's
/// MTL statements and a small OBJ): the loader never panics, and every rejection names the MTL
/// file with a line and a `material.key` field, or the scene file's `objects[0].file` with the
/// mesh's name.
#[test]
fn mutated_mtl_and_obj_files_never_panic_and_errors_name_the_file() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cesta-fuzz-mtl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mtl = "# every statement the loader reads\nnewmtl matte\nKd 0.5 0.25 0.125\nKa 0.1 0.1 0.1\nillum 1\n\n\
               newmtl shiny\nKd 0.2 0.2 0.2\nKs 0.5 0.5 0.5\nNs 40\nillum 2\n\nnewmtl chrome\nKs 0.9 0.9 0.9\nillum 3\n\n\
               newmtl glass\nNi 1.45\nd 0.5\nTr 0.5\nTf 1 1 1\nillum 7\n\nnewmtl lamp\nKd 0 0 0\nKe 4 5 6\n";
    let mut obj = String::from("mtllib m.mtl\n");
    for (i, m) in ["matte", "shiny", "chrome", "glass", "lamp"].iter().enumerate() {
        let x = i as f32 * 2.0;
        obj += &format!("o part{i}\nv {x} 0 0\nv {} 0 0\nv {x} 1 0\nvn 0 0 1\nusemtl {m}\nf {}//1 {}//1 {}//1\n", x + 1.0, 3 * i + 1, 3 * i + 2, 3 * i + 3);
    }
    let scene_text = "[camera]\nposition = [0.0, -5.0, 0.5]\nforward = [0.0, 1.0, 0.0]\nup = [0.0, 0.0, 1.0]\nfov = 45.0\nresolution = [8, 8]\n\n[[objects]]\ntype = \"obj\"\nfile = \"m.obj\"\n";
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    let (mtl_path, obj_path) = (dir.join("m.mtl"), dir.join("m.obj"));
    let mut rng = Rng::new(2026, 21);
    let (mut rejected, mut accepted) = (0usize, 0usize);
    for case in 0..600 {
        // Two thirds of the cases break the MTL, one third the OBJ.
        let (m, o) = if case % 3 == 2 { (mtl.to_string(), mutate(&obj, &mut rng)) } else { (mutate(mtl, &mut rng), obj.clone()) };
        let (m, o) = if case % 5 == 0 { (mutate(&m, &mut rng), o) } else { (m, o) };
        std::fs::write(&mtl_path, &m).unwrap();
        std::fs::write(&obj_path, &o).unwrap();
        let Ok(result) = std::panic::catch_unwind(|| cesta::load::load(&scene)) else {
            panic!("case {case}: the loader panicked on the MTL\n{m}\nand the OBJ\n{o}");
        };
        match result {
            Ok(s) => {
                accepted += 1;
                // What was accepted is what the scene format allows, as the scene file's own.
                for mat in &s.materials {
                    let ok = match &mat.model {
                        Model::Diffuse { albedo } => in_unit(*albedo),
                        Model::Phong { diffuse, specular, exponent } => in_unit(*diffuse) && in_unit(*specular) && (*diffuse + *specular).max_element() <= 1.0 && exponent.is_finite() && *exponent >= 0.0,
                        Model::Mirror { reflectance } => in_unit(*reflectance),
                        Model::Dielectric { ior, ior_outside } => ior.is_finite() && *ior > 0.0 && *ior_outside > 0.0,
                    };
                    assert!(ok, "case {case}: accepted the material {mat:?} from the MTL\n{m}");
                }
                for l in &s.lights {
                    assert!(format!("{l:?}").find("NaN").is_none() && !format!("{l:?}").contains("inf"), "case {case}: accepted the light {l:?}");
                }
            }
            Err(e) => {
                rejected += 1;
                let shown = e.to_string();
                if e.file.ends_with("m.mtl") {
                    assert!(e.line.is_some() && e.field.contains('.'), "case {case}: no line or field in `{shown}` for the MTL\n{m}");
                } else {
                    assert_eq!(e.file, scene, "case {case}: `{shown}`");
                    assert_eq!(e.field, "objects[0].file", "case {case}: `{shown}`");
                    assert!(shown.contains("m.obj") || shown.contains("m.mtl"), "case {case}: the mesh is not named in `{shown}`");
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{rejected} mutated meshes rejected, {accepted} still valid");
    assert!(rejected > 150 && accepted > 50, "the mutations are not testing anything: {rejected} rejected, {accepted} accepted");
}
