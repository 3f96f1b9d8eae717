//! Scene files: TOML read with serde, meshes from OBJ/MTL through tobj. Every error names the file,
//! the line and column, and the field, says what is wrong and what would be valid.
//!
//! The format (see `scenes/*.toml` and the book's "Scene files" page):
//! ```toml
//! [camera]
//! position = [0, -4, 0.2]
//! forward = [0, 1, 0]          # or look_at = [x, y, z]
//! up = [0, 0, 1]
//! fov = 45                     # horizontal, degrees
//! resolution = [512, 512]
//!
//! [render]
//! max_length = 10              # path segments, counting the one from the camera
//! analytic = [1, 1, 1]         # optional: the exact value of every pixel (furnace scenes)
//!
//! [materials.white]
//! type = "diffuse"             # diffuse | phong | mirror | dielectric
//! albedo = [0.8, 0.8, 0.8]
//!
//! [[objects]]
//! type = "triangles"           # triangles | sphere | obj
//! material = "white"
//! positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
//! indices = [[0, 1, 2]]
//! emission = [25, 25, 25]      # optional: an area light (radiance, front side only)
//!
//! [[lights]]
//! type = "point"               # point | directional | background
//! position = [0, 0, 1]
//! intensity = [5, 5, 5]
//! ```

use crate::bsdf::{Material, Model};
use crate::camera::Camera;
use crate::light::Light;
use crate::scene::{Scene, SceneBuilder, Shape};
use glam::Vec3;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// A scene-file error with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// The dotted path of the field, e.g. `objects[2].radius`.
    pub field: String,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
            if let Some(c) = self.column {
                write!(f, ":{c}")?;
            }
        }
        if self.field.is_empty() {
            write!(f, ": {}", self.message)
        } else {
            write!(f, ": `{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

type V3 = [f32; 3];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDesc {
    camera: CameraDesc,
    #[serde(default)]
    render: RenderDesc,
    #[serde(default)]
    materials: BTreeMap<String, MaterialDesc>,
    #[serde(default)]
    objects: Vec<ObjectDesc>,
    #[serde(default)]
    lights: Vec<LightDesc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDesc {
    position: V3,
    forward: Option<V3>,
    look_at: Option<V3>,
    up: V3,
    fov: f32,
    resolution: [u32; 2],
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RenderDesc {
    max_length: Option<u32>,
    analytic: Option<V3>,
}

fn one() -> V3 {
    [1.0; 3]
}
fn one_f() -> f32 {
    1.0
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum MaterialDesc {
    Diffuse {
        albedo: V3,
        #[serde(default)]
        two_sided: bool,
    },
    Phong {
        diffuse: V3,
        specular: V3,
        exponent: f32,
        #[serde(default)]
        two_sided: bool,
    },
    Mirror {
        #[serde(default = "one")]
        reflectance: V3,
        #[serde(default)]
        two_sided: bool,
    },
    Dielectric {
        ior: f32,
        #[serde(default = "one_f")]
        ior_outside: f32,
    },
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum ObjectDesc {
    Triangles {
        material: String,
        positions: Vec<V3>,
        indices: Vec<[u32; 3]>,
        normals: Option<Vec<V3>>,
        emission: Option<V3>,
    },
    Sphere {
        #[serde(alias = "center")]
        centre: V3,
        radius: f32,
        material: String,
        #[serde(default)]
        inward: bool,
        emission: Option<V3>,
    },
    Obj {
        file: String,
        /// Overrides every MTL material.
        material: Option<String>,
        /// Maps MTL material names to scene materials.
        #[serde(default)]
        materials: BTreeMap<String, String>,
        emission: Option<V3>,
        #[serde(default = "one_f")]
        scale: f32,
        #[serde(default)]
        translate: V3,
    },
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum LightDesc {
    Point { position: V3, intensity: V3 },
    Directional { direction: V3, irradiance: V3 },
    Background { radiance: V3 },
}

/// One step of a field path.
#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..offset.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// A line's code without its comment, with the contents of its strings blanked (so brackets and
/// `#` inside strings do not count).
fn line_code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut quote: Option<char> = None;
    let mut escaped = false;
    for c in text.chars() {
        match quote {
            Some(q) => {
                if escaped {
                    escaped = false;
                } else if c == '\\' && q == '"' {
                    escaped = true;
                } else if c == q {
                    quote = None;
                    out.push(c);
                    continue;
                }
                out.push('x');
            }
            None if c == '#' => break,
            None => {
                if c == '"' || c == '\'' {
                    quote = Some(c);
                }
                out.push(c);
            }
        }
    }
    out
}

/// The table a line of a TOML text belongs to, and the key whose value it is in (if any), found
/// from the text alone (for errors where the parser gives no tree to walk). Array-of-tables
/// headers count into an index (`objects[2]`, and `[objects.material]` under it is
/// `objects[2].material`); lines inside a value that spans lines (an array, an inline table)
/// belong to the key that opened it.
fn place_of_line(src: &str, line: usize) -> (String, Option<String>) {
    let mut table = String::new();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut depth = 0i32;
    let mut open_key: Option<String> = None;
    let mut key = None;
    let is_key = |k: &str| !k.is_empty() && k.chars().all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ' '));
    let indexed = |name: &str, counts: &BTreeMap<String, usize>| {
        // Each dotted prefix that is an array of tables gets its element's index.
        let mut out = String::new();
        let mut prefix = String::new();
        for part in name.split('.') {
            let part = part.trim();
            if !prefix.is_empty() {
                prefix.push('.');
                out.push('.');
            }
            prefix.push_str(part);
            out.push_str(part);
            if let Some(n) = counts.get(&prefix) {
                out.push_str(&format!("[{}]", n.saturating_sub(1)));
            }
        }
        out
    };
    for (i, text) in src.lines().take(line).enumerate() {
        let code = line_code(text);
        // `code` has one char for each of `text`'s up to its comment: structure is read from
        // `code`, names from `text` at the same char positions (quoted names keep their letters).
        let original: Vec<char> = text.chars().collect();
        let name_at = |from: usize, to: usize| original[from..to].iter().collect::<String>().trim().replace(['"', '\''], "");
        let t = code.trim();
        let lead = code.chars().take_while(|c| c.is_whitespace()).count();
        let header = if depth == 0 && t.starts_with('[') && t.ends_with(']') && t.chars().count() >= 2 {
            let double = t.starts_with("[[") && t.ends_with("]]") && t.chars().count() >= 4;
            let (skip, n) = (if double { 2 } else { 1 }, t.chars().count());
            let name = name_at(lead + skip, lead + n - skip);
            is_key(&name).then_some((double, name))
        } else {
            None
        };
        if let Some((double, name)) = header {
            if double {
                // A new element of `name`: its own nested arrays start again.
                let nested = format!("{name}.");
                counts.retain(|k, _| !k.starts_with(&nested));
                *counts.entry(name.clone()).or_insert(0) += 1;
            }
            table = indexed(&name, &counts);
            key = None;
            continue;
        }
        let here = if depth == 0 { code.chars().position(|c| c == '=').map(|eq| name_at(0, eq)).filter(|k| is_key(k)) } else { None };
        if i + 1 == line {
            key = here.clone().or_else(|| open_key.clone());
        }
        if here.is_some() {
            open_key = here;
        }
        depth += code.chars().map(|c| match c {
            '[' | '{' => 1,
            ']' | '}' => -1,
            _ => 0,
        }).sum::<i32>();
        depth = depth.max(0);
        if depth == 0 {
            open_key = None;
        }
    }
    (table, key)
}

/// The field a line of unparsable TOML belongs to: its table and key (`objects[2].radius`), or
/// `(top level)` before any header.
fn field_near_line(src: &str, line: usize) -> String {
    match place_of_line(src, line) {
        (t, None) if t.is_empty() => "(top level)".to_string(),
        (t, Some(k)) if t.is_empty() => k,
        (t, None) => t,
        (t, Some(k)) => format!("{t}.{k}"),
    }
}

/// The parsed document, kept for locating fields in error messages.
struct Doc<'a> {
    file: &'a Path,
    src: &'a str,
    doc: Option<toml_edit::Document<&'a str>>,
}

impl Doc<'_> {
    fn span_of(&self, path: &[Seg]) -> Option<std::ops::Range<usize>> {
        let doc = self.doc.as_ref()?;
        let mut item = doc.as_item();
        let mut best = None;
        for seg in path {
            let next = match seg {
                Seg::Key(k) => item.get(k.as_str()),
                Seg::Index(i) => item.get(*i),
            };
            match next {
                Some(n) => {
                    item = n;
                    if let Some(sp) = item.span() {
                        best = Some(sp);
                    }
                }
                None => break,
            }
        }
        best
    }

    fn error(&self, path: &[Seg], message: impl Into<String>) -> SceneError {
        let (line, column) = match self.span_of(path) {
            Some(sp) => {
                let (l, c) = line_col(self.src, sp.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        SceneError { file: self.file.to_path_buf(), line, column, field: path_string(path), message: message.into() }
    }
}

/// Walks every value of the document with its path (for the NaN scan and for naming the field at an
/// offset).
fn walk(item: &toml_edit::Item, path: &mut Vec<Seg>, f: &mut dyn FnMut(&[Seg], &toml_edit::Item)) {
    f(path, item);
    match item {
        toml_edit::Item::Table(t) => {
            for (k, v) in t.iter() {
                path.push(Seg::Key(k.to_string()));
                walk(v, path, f);
                path.pop();
            }
        }
        toml_edit::Item::ArrayOfTables(a) => {
            for (i, t) in a.iter().enumerate() {
                path.push(Seg::Index(i));
                walk(&toml_edit::Item::Table(t.clone()), path, f);
                path.pop();
            }
        }
        toml_edit::Item::Value(v) => walk_value(v, path, f),
        toml_edit::Item::None => {}
    }
}

fn walk_value(v: &toml_edit::Value, path: &mut Vec<Seg>, f: &mut dyn FnMut(&[Seg], &toml_edit::Item)) {
    match v {
        toml_edit::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(Seg::Index(i));
                f(path, &toml_edit::Item::Value(x.clone()));
                walk_value(x, path, f);
                path.pop();
            }
        }
        toml_edit::Value::InlineTable(t) => {
            for (k, x) in t.iter() {
                path.push(Seg::Key(k.to_string()));
                f(path, &toml_edit::Item::Value(x.clone()));
                walk_value(x, path, f);
                path.pop();
            }
        }
        _ => {}
    }
}

/// Loads a scene file.
pub fn load(file: &Path) -> Result<Scene, SceneError> {
    let src = std::fs::read_to_string(file).map_err(|e| SceneError {
        file: file.to_path_buf(),
        line: None,
        column: None,
        field: String::new(),
        message: format!("cannot read the scene file: {e}"),
    })?;
    load_str(&src, file)
}

/// Loads a scene from its text; `file` names it in errors and anchors relative OBJ paths.
pub fn load_str(src: &str, file: &Path) -> Result<Scene, SceneError> {
    let parsed = toml_edit::Document::parse(src);
    let mut d = Doc { file, src, doc: None };
    match parsed {
        Ok(doc) => d.doc = Some(doc),
        Err(e) => {
            let (line, column) = e.span().map(|s| line_col(src, s.start)).map_or((None, None), |(l, c)| (Some(l), Some(c)));
            return Err(SceneError {
                file: file.to_path_buf(),
                line,
                column,
                field: line.map_or_else(String::new, |l| field_near_line(src, l)),
                message: format!("malformed TOML: {}", e.message()),
            });
        }
    }
    // Non-finite numbers anywhere (TOML allows `nan` and `inf`) are rejected with their location.
    let mut bad: Option<SceneError> = None;
    if let Some(doc) = &d.doc {
        walk(doc.as_item(), &mut Vec::new(), &mut |path, item| {
            if bad.is_none() {
                if let Some(x) = item.as_float() {
                    if !x.is_finite() {
                        bad = Some(d.error(path, format!("{x} is not a finite number; every number must be finite")));
                    }
                }
            }
        });
    }
    if let Some(e) = bad {
        return Err(e);
    }
    let desc: FileDesc = toml::from_str(src).map_err(|e| {
        let span = e.span();
        let span_start = span.clone();
        let (line, column) = span.clone().map(|s| line_col(src, s.start)).map_or((None, None), |(l, c)| (Some(l), Some(c)));
        // Name the innermost field whose span holds the error.
        let mut field = String::new();
        if let (Some(doc), Some(sp)) = (&d.doc, span) {
            let mut best_len = usize::MAX;
            walk(doc.as_item(), &mut Vec::new(), &mut |path, item| {
                if let Some(s) = item.span() {
                    if s.start <= sp.start && sp.end <= s.end.max(s.start + 1) && s.len() <= best_len && !path.is_empty() {
                        best_len = s.len();
                        field = path_string(path);
                    }
                }
            });
        }
        let message = e.message().trim().to_string();
        if field.is_empty() {
            // No value's span holds the error (a missing field, reported at its table; the root
            // table's span is empty at offset 0): name the table from the text, and the field the
            // message names.
            let root = span_start == Some(0..0);
            let missing = message.strip_prefix("missing field `").and_then(|m| m.split('`').next());
            let table = if root { String::new() } else { line.map_or_else(String::new, |l| place_of_line(src, l).0) };
            field = match (missing, table.is_empty()) {
                (Some(m), true) => m.to_string(),
                (Some(m), false) => format!("{table}.{m}"),
                (None, _) => line.map_or_else(String::new, |l| field_near_line(src, l)),
            };
        }
        SceneError { file: file.to_path_buf(), line, column, field, message }
    })?;
    build(&d, desc)
}

fn key(k: &str) -> Seg {
    Seg::Key(k.to_string())
}

fn check_colour(d: &Doc, path: &[Seg], c: V3, what: &str) -> Result<Vec3, SceneError> {
    if c.iter().any(|&x| x < 0.0) {
        return Err(d.error(path, format!("{what} must be non-negative in every channel, got {c:?}")));
    }
    Ok(Vec3::from(c))
}

fn check_albedo(d: &Doc, path: &[Seg], c: V3) -> Result<Vec3, SceneError> {
    let v = check_colour(d, path, c, "a reflectance")?;
    if v.max_element() > 1.0 {
        return Err(d.error(path, format!("a reflectance must lie in [0, 1] (energy conservation), got {c:?}")));
    }
    Ok(v)
}

fn check_dir(d: &Doc, path: &[Seg], v: V3) -> Result<Vec3, SceneError> {
    let v3 = Vec3::from(v);
    if !(v3.length() > 0.0) {
        return Err(d.error(path, "a direction must have non-zero length"));
    }
    Ok(v3.normalize())
}

fn build(d: &Doc, desc: FileDesc) -> Result<Scene, SceneError> {
    // Camera.
    let c = &desc.camera;
    let cam_path = |k: &str| vec![key("camera"), key(k)];
    let position = Vec3::from(c.position);
    let forward = match (c.forward, c.look_at) {
        (Some(f), None) => check_dir(d, &cam_path("forward"), f)?,
        (None, Some(t)) => check_dir(d, &cam_path("look_at"), (Vec3::from(t) - position).into())?,
        _ => return Err(d.error(&[key("camera")], "give exactly one of `forward` and `look_at`")),
    };
    let up = check_dir(d, &cam_path("up"), c.up)?;
    if forward.cross(up).length() < 1e-6 {
        return Err(d.error(&cam_path("up"), "`up` must not be parallel to the viewing direction"));
    }
    if !(c.fov > 0.0 && c.fov < 180.0) {
        return Err(d.error(&cam_path("fov"), format!("the field of view must lie in (0, 180) degrees, got {}", c.fov)));
    }
    if c.resolution[0] == 0 || c.resolution[1] == 0 || c.resolution[0] > 16384 || c.resolution[1] > 16384 {
        return Err(d.error(&cam_path("resolution"), format!("the resolution must be 1 to 16384 pixels a side, got {:?}", c.resolution)));
    }
    let camera = Camera::new(position, forward, up, c.fov, c.resolution[0], c.resolution[1]);

    let mut b = SceneBuilder::default();
    if let Some(l) = desc.render.max_length {
        if l < 1 {
            return Err(d.error(&[key("render"), key("max_length")], format!("the maximum path length is {l}; give at least 1 segment")));
        }
        b.max_length = Some(l);
    }
    if let Some(a) = desc.render.analytic {
        if a.iter().any(|c| *c < 0.0) {
            return Err(d.error(&[key("render"), key("analytic")], format!("the exact pixel value must not be negative, got {a:?}")));
        }
        b.analytic = Some(Vec3::from(a));
    }

    // Materials.
    let mut names: BTreeMap<String, u32> = BTreeMap::new();
    for (name, m) in &desc.materials {
        let p = |k: &str| vec![key("materials"), key(name), key(k)];
        let (model, two_sided) = match *m {
            MaterialDesc::Diffuse { albedo, two_sided } => (Model::Diffuse { albedo: check_albedo(d, &p("albedo"), albedo)? }, two_sided),
            MaterialDesc::Phong { diffuse, specular, exponent, two_sided } => {
                let kd = check_albedo(d, &p("diffuse"), diffuse)?;
                let ks = check_albedo(d, &p("specular"), specular)?;
                if (kd + ks).max_element() > 1.0 {
                    return Err(d.error(&p("specular"), "diffuse + specular must not exceed 1 in any channel"));
                }
                if !(exponent >= 0.0) {
                    return Err(d.error(&p("exponent"), format!("the Phong exponent must be ≥ 0, got {exponent}")));
                }
                (Model::Phong { diffuse: kd, specular: ks, exponent }, two_sided)
            }
            MaterialDesc::Mirror { reflectance, two_sided } => {
                (Model::Mirror { reflectance: check_albedo(d, &p("reflectance"), reflectance)? }, two_sided)
            }
            MaterialDesc::Dielectric { ior, ior_outside } => {
                for (k, v) in [("ior", ior), ("ior_outside", ior_outside)] {
                    if !(v > 0.0) {
                        return Err(d.error(&p(k), format!("an index of refraction must be positive, got {v}")));
                    }
                }
                (Model::Dielectric { ior, ior_outside }, true)
            }
        };
        names.insert(name.clone(), b.materials.len() as u32);
        b.materials.push(Material { name: name.clone(), model, two_sided });
    }
    let lookup = |names: &BTreeMap<String, u32>, path: &[Seg], name: &str| -> Result<u32, SceneError> {
        names.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = names.keys().map(String::as_str).collect();
            d.error(path, format!("unknown material `{name}`; defined materials: {}", if known.is_empty() { "none".to_string() } else { known.join(", ") }))
        })
    };

    // Objects.
    for (i, o) in desc.objects.iter().enumerate() {
        let p = |k: &str| vec![key("objects"), Seg::Index(i), key(k)];
        match o {
            ObjectDesc::Triangles { material, positions, indices, normals, emission } => {
                let m = lookup(&names, &p("material"), material)?;
                let e = match emission {
                    Some(e) => check_colour(d, &p("emission"), *e, "emission")?,
                    None => Vec3::ZERO,
                };
                if let Some(n) = normals {
                    if n.len() != positions.len() {
                        return Err(d.error(&p("normals"), format!("{} normals for {} positions: give one per position", n.len(), positions.len())));
                    }
                }
                for (j, t) in indices.iter().enumerate() {
                    if let Some(&bad) = t.iter().find(|&&k| k as usize >= positions.len()) {
                        let mut path = p("indices");
                        path.push(Seg::Index(j));
                        return Err(d.error(&path, format!("index {bad} out of range: there are {} positions (0 to {})", positions.len(), positions.len().saturating_sub(1))));
                    }
                    let v = t.map(|k| Vec3::from(positions[k as usize]));
                    let ns = normals.as_ref().map(|n| t.map(|k| Vec3::from(n[k as usize]).normalize_or_zero()));
                    add_triangle(&mut b, v, m, e, ns);
                }
            }
            ObjectDesc::Sphere { centre, radius, material, inward, emission } => {
                let m = lookup(&names, &p("material"), material)?;
                if !(*radius > 0.0) {
                    return Err(d.error(&p("radius"), format!("a sphere's radius must be positive, got {radius}")));
                }
                let e = match emission {
                    Some(e) => check_colour(d, &p("emission"), *e, "emission")?,
                    None => Vec3::ZERO,
                };
                b.add(Shape::Sphere { centre: Vec3::from(*centre), radius: *radius, inward: *inward }, m, e, None);
            }
            ObjectDesc::Obj { file, material, materials, emission, scale, translate } => {
                let path = d.file.parent().unwrap_or(Path::new(".")).join(file);
                let e = match emission {
                    Some(e) => Some(check_colour(d, &p("emission"), *e, "emission")?),
                    None => None,
                };
                if !(*scale > 0.0) {
                    return Err(d.error(&p("scale"), format!("scale must be positive, got {scale}")));
                }
                let override_m = match material {
                    Some(mn) => Some(lookup(&names, &p("material"), mn)?),
                    None => None,
                };
                let mut map = BTreeMap::new();
                for (mtl, scene_m) in materials {
                    let mut mp = p("materials");
                    mp.push(key(mtl));
                    map.insert(mtl.clone(), lookup(&names, &mp, scene_m)?);
                }
                load_obj(d, &p("file"), &path, &mut b, override_m, &map, e, *scale, Vec3::from(*translate))?;
            }
        }
    }

    // Lights.
    for (i, l) in desc.lights.iter().enumerate() {
        let p = |k: &str| vec![key("lights"), Seg::Index(i), key(k)];
        b.lights.push(match *l {
            LightDesc::Point { position, intensity } => {
                Light::Point { position: Vec3::from(position), intensity: check_colour(d, &p("intensity"), intensity, "intensity")? }
            }
            LightDesc::Directional { direction, irradiance } => Light::Directional {
                direction: check_dir(d, &p("direction"), direction)?,
                irradiance: check_colour(d, &p("irradiance"), irradiance, "irradiance")?,
            },
            LightDesc::Background { radiance } => {
                if desc.lights.iter().filter(|l| matches!(l, LightDesc::Background { .. })).count() > 1 {
                    return Err(d.error(&[key("lights"), Seg::Index(i)], "only one background light is allowed"));
                }
                Light::Background { radiance: check_colour(d, &p("radiance"), radiance, "radiance")? }
            }
        });
    }
    Ok(b.build(camera))
}

/// Adds a triangle unless it is degenerate (zero area: it has no normal and can never be hit).
fn add_triangle(b: &mut SceneBuilder, v: [Vec3; 3], m: u32, e: Vec3, ns: Option<[Vec3; 3]>) {
    if (v[1] - v[0]).cross(v[2] - v[0]).length_squared() > 0.0 {
        let ns = ns.filter(|n| n.iter().all(|x| x.length_squared() > 0.0));
        b.add(Shape::Triangle { p: v }, m, e, ns);
    }
}

/// Maps an MTL material to a cesta material: `illum` 4, 6, 7 (or a dissolve below 1) → dielectric with
/// `Ni`; `illum` 3, 5 → mirror of `Ks`; a non-zero `Ks` with `Ns` → Phong; otherwise Lambertian `Kd`.
fn mtl_material(file: &str, m: &tobj::Material) -> Material {
    let kd = Vec3::from(m.diffuse.unwrap_or([0.8; 3])).clamp(Vec3::ZERO, Vec3::ONE);
    let ks = Vec3::from(m.specular.unwrap_or([0.0; 3])).clamp(Vec3::ZERO, Vec3::ONE);
    let illum = m.illumination_model.unwrap_or(2);
    let model = if matches!(illum, 4 | 6 | 7) || m.dissolve.is_some_and(|x| x < 1.0) {
        Model::Dielectric { ior: m.optical_density.filter(|&x| x > 0.0).unwrap_or(1.5), ior_outside: 1.0 }
    } else if matches!(illum, 3 | 5) {
        Model::Mirror { reflectance: if ks.max_element() > 0.0 { ks } else { Vec3::ONE } }
    } else if ks.max_element() > 0.0 && m.shininess.is_some_and(|n| n > 0.0) {
        let total = (kd + ks).max_element();
        let s = if total > 1.0 { 1.0 / total } else { 1.0 };
        Model::Phong { diffuse: kd * s, specular: ks * s, exponent: m.shininess.unwrap_or(1.0) }
    } else {
        Model::Diffuse { albedo: kd }
    };
    let two_sided = matches!(model, Model::Dielectric { .. });
    Material { name: format!("{file}:{}", m.name), model, two_sided }
}

#[allow(clippy::too_many_arguments)]
fn load_obj(
    d: &Doc,
    field: &[Seg],
    path: &Path,
    b: &mut SceneBuilder,
    override_m: Option<u32>,
    map: &BTreeMap<String, u32>,
    emission: Option<Vec3>,
    scale: f32,
    translate: Vec3,
) -> Result<(), SceneError> {
    if !path.is_file() {
        return Err(d.error(field, format!("cannot open the OBJ file {}: no such file", path.display())));
    }
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, mtls) = tobj::load_obj(path, &opts).map_err(|e| d.error(field, format!("cannot read the OBJ file {}: {e}", path.display())))?;
    let mtls = match mtls {
        Ok(m) => m,
        Err(e) if override_m.is_none() => {
            return Err(d.error(field, format!("cannot read the MTL of {}: {e}; give `material` to override it", path.display())))
        }
        Err(_) => Vec::new(),
    };
    let stem = path.file_name().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let mut mtl_index: BTreeMap<usize, u32> = BTreeMap::new();
    for mesh_model in &models {
        let mesh = &mesh_model.mesh;
        let m = match override_m {
            Some(m) => m,
            None => match mesh.material_id {
                Some(id) if id < mtls.len() => {
                    if let Some(&m) = map.get(&mtls[id].name) {
                        m
                    } else if let Some(&m) = mtl_index.get(&id) {
                        m
                    } else {
                        b.materials.push(mtl_material(&stem, &mtls[id]));
                        let m = (b.materials.len() - 1) as u32;
                        mtl_index.insert(id, m);
                        m
                    }
                }
                _ => {
                    return Err(d.error(field, format!("mesh `{}` in {} has no material: give `material` in the scene file", mesh_model.name, path.display())))
                }
            },
        };
        let e = emission.unwrap_or_else(|| {
            mesh.material_id.and_then(|id| mtls.get(id)).and_then(|mt| mt.emissive).map_or(Vec3::ZERO, |k| Vec3::from(k).max(Vec3::ZERO))
        });
        let pos = |k: u32| Vec3::from_slice(&mesh.positions[3 * k as usize..3 * k as usize + 3]) * scale + translate;
        let has_n = mesh.normals.len() == mesh.positions.len();
        let nor = |k: u32| Vec3::from_slice(&mesh.normals[3 * k as usize..3 * k as usize + 3]).normalize_or_zero();
        for t in mesh.indices.chunks_exact(3) {
            let v = [pos(t[0]), pos(t[1]), pos(t[2])];
            if v.iter().any(|x| !x.is_finite()) {
                return Err(d.error(field, format!("{}: a vertex of mesh `{}` is not finite", path.display(), mesh_model.name)));
            }
            let ns = has_n.then(|| [nor(t[0]), nor(t[1]), nor(t[2])]);
            add_triangle(b, v, m, e, ns);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{field_near_line, place_of_line};

    const TEXT: &str = r#"max_length = 8
[camera]
fov = 45 # a comment with [brackets]
name = "a [not a header] # nor a comment"

[[objects]]
type = "mesh"
[[objects]]
vertices = [
  [0, 2, 3],
  [[0, 1], [2, 3]],
]
spheres = [{ type = "sphere", radius = 1 },
  { type = "sphere", radius = 2 }]
[objects.material]
albedo = [1, 1, 1]
[[lights]]
[[lights.parts]]
a = 1
[[lights]]
[[lights.parts]]
b = 2
[materials."white paint"]
"albedo" = [1, 1, 1]
"#;

    fn at(line: usize) -> String {
        field_near_line(TEXT, line)
    }

    #[test]
    fn lines_name_their_table_and_key() {
        assert_eq!(at(1), "max_length");
        assert_eq!(at(3), "camera.fov");
        assert_eq!(at(4), "camera.name");
        assert_eq!(at(5), "camera");
        assert_eq!(at(7), "objects[0].type");
        // Inside a multi-line array: its rows are not headers, and belong to its key.
        assert_eq!(at(10), "objects[1].vertices");
        assert_eq!(at(11), "objects[1].vertices");
        assert_eq!(at(12), "objects[1].vertices");
        // Inline tables inside an array belong to the array's key.
        assert_eq!(at(14), "objects[1].spheres");
        assert_eq!(at(16), "objects[1].material.albedo");
        // Nested arrays of tables restart their index in each parent element.
        assert_eq!(at(19), "lights[0].parts[0].a");
        assert_eq!(at(22), "lights[1].parts[0].b");
        assert_eq!(place_of_line(TEXT, 15).0, "objects[1].material");
        // Quoted names keep their letters.
        assert_eq!(at(24), "materials.white paint.albedo");
    }
}
