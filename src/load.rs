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
use glam::Vec3A;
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

/// A number read as an `f32`: an integer or a float of the file that a 32-bit float holds (finite,
/// not so large it becomes infinite, not so small it becomes 0), else an error with the value as
/// written.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct F(f32);

impl<'de> Deserialize<'de> for F {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = F;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number")
            }
            fn visit_f64<E: serde::de::Error>(self, x: f64) -> Result<F, E> {
                crate::options::check_f32(x).map(F).map_err(|why| E::custom(format!("{}: {why}", show(x))))
            }
            fn visit_i64<E: serde::de::Error>(self, x: i64) -> Result<F, E> {
                self.visit_f64(x as f64)
            }
            fn visit_u64<E: serde::de::Error>(self, x: u64) -> Result<F, E> {
                self.visit_f64(x as f64)
            }
        }
        d.deserialize_any(Visit)
    }
}

/// A number as a reader would write it: `1e40`, `0.5`.
fn show(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e7).contains(&x.abs()) { format!("{x:e}") } else { x.to_string() }
}

/// Exactly `N` values of `T` (an array of another length is an error, not cut or padded).
#[derive(Clone, Copy, Debug)]
struct Fixed<T, const N: usize>([T; N]);

impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> Deserialize<'de> for Fixed<T, N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit<T, const N: usize>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de> + Copy + Default, const N: usize> serde::de::Visitor<'de> for Visit<T, N> {
            type Value = Fixed<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of {N} numbers")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = [T::default(); N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq.next_element()?.ok_or_else(|| serde::de::Error::custom(format!("{i} values where {N} are needed: give exactly {N}")))?;
                }
                let mut extra = 0usize;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(serde::de::Error::custom(format!("{} values where {N} are needed: give exactly {N}", N + extra)));
                }
                Ok(Fixed(out))
            }
        }
        d.deserialize_seq(Visit::<T, N>(std::marker::PhantomData))
    }
}

type V3 = Fixed<F, 3>;

impl Default for V3 {
    fn default() -> Self {
        Fixed([F(0.0); 3])
    }
}

impl V3 {
    fn vec(self) -> Vec3A {
        Vec3A::new(self.0[0].0, self.0[1].0, self.0[2].0)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDesc {
    camera: CameraDesc,
    #[serde(default)]
    render: RenderDesc,
    #[serde(default)]
    materials: BTreeMap<String, MaterialEntry>,
    #[serde(default)]
    objects: Vec<ObjectEntry>,
    #[serde(default)]
    lights: Vec<LightEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDesc {
    position: V3,
    forward: Option<V3>,
    look_at: Option<V3>,
    up: V3,
    fov: F,
    resolution: Fixed<u32, 2>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RenderDesc {
    max_length: Option<u32>,
    analytic: Option<V3>,
}

// The entries of `[materials.*]`, `[[objects]]` and `[[lights]]` are read as one flat table each
// (every field of every type), then checked against their `type` here: so that an error inside any
// entry (a wrong type, a wrong length, an unknown field) is located at its own field by the TOML
// parser. (Serde's tagged enums buffer an entry first and lose the location: every error was
// reported at the first entry's header.)

/// A `[materials.NAME]` table: `type` = diffuse | phong | mirror | dielectric.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialEntry {
    #[serde(rename = "type")]
    kind: Option<String>,
    albedo: Option<V3>,
    diffuse: Option<V3>,
    specular: Option<V3>,
    exponent: Option<F>,
    reflectance: Option<V3>,
    two_sided: Option<bool>,
    ior: Option<F>,
    ior_outside: Option<F>,
}

/// An `[[objects]]` table: `type` = triangles | sphere | obj.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectEntry {
    #[serde(rename = "type")]
    kind: Option<String>,
    material: Option<String>,
    emission: Option<V3>,
    positions: Option<Vec<V3>>,
    indices: Option<Vec<Fixed<u32, 3>>>,
    normals: Option<Vec<V3>>,
    #[serde(alias = "center")]
    centre: Option<V3>,
    radius: Option<F>,
    inward: Option<bool>,
    file: Option<String>,
    /// Maps MTL material names to scene materials.
    materials: Option<BTreeMap<String, String>>,
    scale: Option<F>,
    translate: Option<V3>,
}

/// An `[[lights]]` table: `type` = point | directional | background.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightEntry {
    #[serde(rename = "type")]
    kind: Option<String>,
    position: Option<V3>,
    intensity: Option<V3>,
    direction: Option<V3>,
    irradiance: Option<V3>,
    radiance: Option<V3>,
}

/// The fields each type of entry takes (`required`, then `optional`), for checking a flat entry.
struct EntryType {
    name: &'static str,
    required: &'static [&'static str],
    optional: &'static [&'static str],
}

const MATERIAL_TYPES: &[EntryType] = &[
    EntryType { name: "diffuse", required: &["albedo"], optional: &["two_sided"] },
    EntryType { name: "phong", required: &["diffuse", "specular", "exponent"], optional: &["two_sided"] },
    EntryType { name: "mirror", required: &[], optional: &["reflectance", "two_sided"] },
    EntryType { name: "dielectric", required: &["ior"], optional: &["ior_outside"] },
];

const OBJECT_TYPES: &[EntryType] = &[
    EntryType { name: "triangles", required: &["material", "positions", "indices"], optional: &["normals", "emission"] },
    EntryType { name: "sphere", required: &["centre", "radius", "material"], optional: &["inward", "emission"] },
    EntryType { name: "obj", required: &["file"], optional: &["material", "materials", "emission", "scale", "translate"] },
];

const LIGHT_TYPES: &[EntryType] = &[
    EntryType { name: "point", required: &["position", "intensity"], optional: &[] },
    EntryType { name: "directional", required: &["direction", "irradiance"], optional: &[] },
    EntryType { name: "background", required: &["radiance"], optional: &[] },
];

/// The type of the entry at `path` (a table of `section`), with every field it has (`present`)
/// checked to be one of its type's and every field its type needs given.
fn entry_type<'t>(d: &Doc, path: &[Seg], section: &str, kind: Option<&str>, present: &[(&str, bool)], types: &'t [EntryType]) -> Result<&'t EntryType, SceneError> {
    let names: Vec<&str> = types.iter().map(|t| t.name).collect();
    let at = |k: &str| {
        let mut p = path.to_vec();
        p.push(key(k));
        p
    };
    let Some(kind) = kind else {
        return Err(d.error(path, format!("this {section} has no `type`: give one of {}", names.join(", "))));
    };
    let Some(t) = types.iter().find(|t| t.name == kind) else {
        return Err(d.error(&at("type"), format!("unknown {section} type `{kind}`; valid types: {}", names.join(", "))));
    };
    let fields = || t.required.iter().chain(t.optional).copied().collect::<Vec<_>>().join(", ");
    for &(name, given) in present {
        if given && !t.required.contains(&name) && !t.optional.contains(&name) {
            return Err(d.error(&at(name), format!("`{name}` is not a field of a {kind} {section} (its fields: type, {})", fields())));
        }
    }
    for &name in t.required {
        if !present.iter().any(|&(n, given)| n == name && given) {
            return Err(d.error(path, format!("missing field `{name}`: a {kind} {section} needs {}", t.required.join(", "))));
        }
    }
    Ok(t)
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

/// Loads a scene file (meshes only from its folder: [`LoadOptions`]).
///
/// # Errors
/// Whatever is wrong with the file or a mesh it names, located: file, line, column, field.
pub fn load(file: &Path) -> Result<Scene, SceneError> {
    load_with(file, LoadOptions::default())
}

/// Loads a scene file with `options`.
///
/// # Errors
/// As [`load`].
pub fn load_with(file: &Path, options: LoadOptions) -> Result<Scene, SceneError> {
    let whole = |message: String| SceneError { file: file.to_path_buf(), line: None, column: None, field: String::new(), message };
    let bytes = read_regular(file, MAX_SCENE_BYTES).map_err(|why| whole(format!("cannot read the scene file: {why}")))?;
    let src = match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            let text = String::from_utf8_lossy(&bytes[..at]);
            let (line, column) = line_col(&text, text.len());
            return Err(SceneError {
                file: file.to_path_buf(),
                line: Some(line),
                column: Some(column),
                field: field_near_line(&String::from_utf8_lossy(&bytes), line),
                message: format!("not UTF-8 text: byte 0x{:02x} is not part of a character (a scene file is UTF-8 TOML)", bytes[at]),
            });
        }
    };
    load_str_with(&src, file, options)
}

/// Loads a scene from its text; `file` names it in errors and anchors relative OBJ paths.
///
/// # Errors
/// As [`load`].
pub fn load_str(src: &str, file: &Path) -> Result<Scene, SceneError> {
    load_str_with(src, file, LoadOptions::default())
}

/// [`load_str`] with `options`.
///
/// # Errors
/// As [`load`].
pub fn load_str_with(src: &str, file: &Path, options: LoadOptions) -> Result<Scene, SceneError> {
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
        let mut message = e.message().trim().to_string();
        // An unknown key has no value span of its own (the walk above finds the table holding it,
        // or the whole array of tables): its line names it.
        if message.starts_with("unknown field `") {
            if let Some(l) = line {
                field = field_near_line(src, l);
            }
        }
        // An unknown field of an entry: list the fields of its type, not of every type.
        if let (Some(unknown), Some(doc)) = (message.strip_prefix("unknown field `").and_then(|m| m.split('`').next()), &d.doc) {
            let parts: Vec<&str> = field.split(['.', '[', ']']).filter(|p| !p.is_empty()).collect();
            let entry = match parts.as_slice() {
                ["objects", i, _] => i.parse::<usize>().ok().and_then(|i| doc.get("objects")?.get(i)).map(|t| (t, "object", OBJECT_TYPES)),
                ["lights", i, _] => i.parse::<usize>().ok().and_then(|i| doc.get("lights")?.get(i)).map(|t| (t, "light", LIGHT_TYPES)),
                ["materials", name, _] => doc.get("materials").and_then(|m| m.get(*name)).map(|t| (t, "material", MATERIAL_TYPES)),
                _ => None,
            };
            if let Some((table, section, types)) = entry {
                let kind = table.get("type").and_then(|t| t.as_str());
                if let Some(t) = types.iter().find(|t| Some(t.name) == kind) {
                    let fields: Vec<&str> = t.required.iter().chain(t.optional).copied().collect();
                    message = format!("unknown field `{unknown}`; a {} {section}'s fields are type, {}", t.name, fields.join(", "));
                }
            }
        }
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
    build(&d, desc, options)
}

fn key(k: &str) -> Seg {
    Seg::Key(k.to_string())
}

/// The longest path a scene (`max_length`) or `--max-length` may ask for, in segments: subpaths
/// are stored whole, so this bounds their memory (a few MB a thread).
pub const MAX_PATH_LENGTH: u32 = 65_535;

/// The largest coordinate or length a scene may give (10⁹): what is computed from lengths must
/// stay finite in 32-bit floats (up to 3.4·10³⁸) — squared distances, the squared length of a
/// cross product of edges (the fourth power of a length), and a light's power, its emission
/// (up to [`MAX_RADIOMETRIC`]) times its area.
pub const MAX_LENGTH: f32 = 1e9;

/// The smallest sphere radius and OBJ scale (10⁻⁹): their squares must stay normal 32-bit floats
/// (and a sphere's area times its emission non-zero).
pub const MIN_LENGTH: f32 = 1e-9;

/// The largest emitted radiance, intensity or irradiance (10¹⁵): sums and squares of pixel values
/// must stay finite in 32-bit floats.
pub const MAX_RADIOMETRIC: f32 = 1e15;

fn check_colour(d: &Doc, path: &[Seg], c: V3, what: &str) -> Result<Vec3A, SceneError> {
    let v = c.vec();
    if v.min_element() < 0.0 {
        return Err(d.error(path, format!("{what} must be non-negative in every channel, got {:?}", v.to_array())));
    }
    if v.max_element() > MAX_RADIOMETRIC {
        return Err(d.error(path, format!("{what} must be at most {MAX_RADIOMETRIC:e} in every channel (sums and squares of pixel values must stay finite in 32-bit floats), got {:?}", v.to_array())));
    }
    Ok(v)
}

fn check_albedo(d: &Doc, path: &[Seg], c: V3) -> Result<Vec3A, SceneError> {
    let v = check_colour(d, path, c, "a reflectance")?;
    if v.max_element() > 1.0 {
        return Err(d.error(path, format!("a reflectance must lie in [0, 1] (energy conservation), got {:?}", v.to_array())));
    }
    Ok(v)
}

fn check_dir(d: &Doc, path: &[Seg], v: Vec3A) -> Result<Vec3A, SceneError> {
    let n = v.normalize_or_zero();
    if !(v.length() > 0.0 && v.is_finite() && n.length() > 0.5) {
        return Err(d.error(path, format!("a direction must have non-zero, finite length, got {:?}", v.to_array())));
    }
    Ok(n)
}

/// A position: every coordinate within ±[`MAX_LENGTH`].
fn check_point(d: &Doc, path: &[Seg], v: Vec3A) -> Result<Vec3A, SceneError> {
    if v.abs().max_element() > MAX_LENGTH {
        return Err(d.error(path, format!("coordinates must lie within ±{MAX_LENGTH:e} (products of lengths must stay finite in 32-bit floats), got {:?}", v.to_array())));
    }
    Ok(v)
}

/// A positive length from [`MIN_LENGTH`] to [`MAX_LENGTH`].
fn check_length(d: &Doc, path: &[Seg], x: f32, what: &str) -> Result<f32, SceneError> {
    if !(x > 0.0) {
        return Err(d.error(path, format!("{what} must be positive, got {x}")));
    }
    if !(MIN_LENGTH..=MAX_LENGTH).contains(&x) {
        return Err(d.error(path, format!("{what} must lie from {MIN_LENGTH:e} to {MAX_LENGTH:e} (its square, area and power must stay finite, normal 32-bit floats), got {x:e}")));
    }
    Ok(x)
}

/// What `load` may read besides the scene file.
#[derive(Clone, Copy, Debug, Default)]
pub struct LoadOptions {
    /// Meshes (and their MTL files) outside the scene file's folder. Off by default: a scene
    /// written by someone else must not read, or echo in its error messages, files elsewhere on
    /// the machine (`cesta --allow-outside-meshes`).
    pub allow_outside: bool,
}

fn build(d: &Doc, desc: FileDesc, options: LoadOptions) -> Result<Scene, SceneError> {
    // Camera.
    let c = &desc.camera;
    let cam_path = |k: &str| vec![key("camera"), key(k)];
    let position = check_point(d, &cam_path("position"), c.position.vec())?;
    let forward = match (c.forward, c.look_at) {
        (Some(f), None) => check_dir(d, &cam_path("forward"), f.vec())?,
        (None, Some(t)) => check_dir(d, &cam_path("look_at"), check_point(d, &cam_path("look_at"), t.vec())? - position)?,
        _ => return Err(d.error(&[key("camera")], "give exactly one of `forward` and `look_at`")),
    };
    let up = check_dir(d, &cam_path("up"), c.up.vec())?;
    if forward.cross(up).length() < 1e-6 {
        return Err(d.error(&cam_path("up"), "`up` must not be parallel to the viewing direction"));
    }
    let fov = c.fov.0;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(d.error(&cam_path("fov"), format!("the field of view must lie in (0, 180) degrees, got {fov}")));
    }
    let [width, height] = c.resolution.0;
    if width == 0 || height == 0 || width > 16384 || height > 16384 {
        return Err(d.error(&cam_path("resolution"), format!("the resolution must be 1 to 16384 pixels a side, got [{width}, {height}]")));
    }
    let camera = Camera::new(position, forward, up, fov, width, height);

    let mut b = SceneBuilder::default();
    if let Some(l) = desc.render.max_length {
        if !(1..=MAX_PATH_LENGTH).contains(&l) {
            return Err(d.error(&[key("render"), key("max_length")], format!("the maximum path length is {l}; give 1 to {MAX_PATH_LENGTH} segments")));
        }
        b.max_length = Some(l);
    }
    if let Some(a) = desc.render.analytic {
        b.analytic = Some(check_colour(d, &[key("render"), key("analytic")], a, "the exact pixel value")?);
    }

    // Materials.
    let mut names: BTreeMap<String, u32> = BTreeMap::new();
    for (name, m) in &desc.materials {
        let here = [key("materials"), key(name)];
        let p = |k: &str| vec![key("materials"), key(name), key(k)];
        let present = [
            ("albedo", m.albedo.is_some()),
            ("diffuse", m.diffuse.is_some()),
            ("specular", m.specular.is_some()),
            ("exponent", m.exponent.is_some()),
            ("reflectance", m.reflectance.is_some()),
            ("two_sided", m.two_sided.is_some()),
            ("ior", m.ior.is_some()),
            ("ior_outside", m.ior_outside.is_some()),
        ];
        let t = entry_type(d, &here, "material", m.kind.as_deref(), &present, MATERIAL_TYPES)?;
        let two_sided = m.two_sided.unwrap_or(false);
        let (model, two_sided) = match t.name {
            "diffuse" => (Model::Diffuse { albedo: check_albedo(d, &p("albedo"), m.albedo.unwrap_or_default())? }, two_sided),
            "phong" => {
                let kd = check_albedo(d, &p("diffuse"), m.diffuse.unwrap_or_default())?;
                let ks = check_albedo(d, &p("specular"), m.specular.unwrap_or_default())?;
                if (kd + ks).max_element() > 1.0 {
                    return Err(d.error(&p("specular"), "diffuse + specular must not exceed 1 in any channel"));
                }
                let exponent = m.exponent.unwrap_or_default().0;
                check_exponent(exponent).map_err(|why| d.error(&p("exponent"), why))?;
                (Model::Phong { diffuse: kd, specular: ks, exponent }, two_sided)
            }
            "mirror" => {
                let r = match m.reflectance {
                    Some(r) => check_albedo(d, &p("reflectance"), r)?,
                    None => Vec3A::ONE,
                };
                (Model::Mirror { reflectance: r }, two_sided)
            }
            _ => {
                let ior = m.ior.unwrap_or_default().0;
                let ior_outside = m.ior_outside.map_or(1.0, |x| x.0);
                for (k, v) in [("ior", ior), ("ior_outside", ior_outside)] {
                    check_ior(v).map_err(|why| d.error(&p(k), why))?;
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
        let here = [key("objects"), Seg::Index(i)];
        let p = |k: &str| vec![key("objects"), Seg::Index(i), key(k)];
        let present = [
            ("material", o.material.is_some()),
            ("emission", o.emission.is_some()),
            ("positions", o.positions.is_some()),
            ("indices", o.indices.is_some()),
            ("normals", o.normals.is_some()),
            ("centre", o.centre.is_some()),
            ("radius", o.radius.is_some()),
            ("inward", o.inward.is_some()),
            ("file", o.file.is_some()),
            ("materials", o.materials.is_some()),
            ("scale", o.scale.is_some()),
            ("translate", o.translate.is_some()),
        ];
        let t = entry_type(d, &here, "object", o.kind.as_deref(), &present, OBJECT_TYPES)?;
        let emission = match o.emission {
            Some(e) => Some(check_colour(d, &p("emission"), e, "emission")?),
            None => None,
        };
        match t.name {
            "triangles" => {
                let m = lookup(&names, &p("material"), o.material.as_deref().unwrap_or_default())?;
                let e = emission.unwrap_or(Vec3A::ZERO);
                let positions = o.positions.as_deref().unwrap_or_default();
                for (j, v) in positions.iter().enumerate() {
                    let mut path = p("positions");
                    path.push(Seg::Index(j));
                    check_point(d, &path, v.vec())?;
                }
                let normals = o.normals.as_deref();
                if let Some(n) = normals {
                    if n.len() != positions.len() {
                        return Err(d.error(&p("normals"), format!("{} normals for {} positions: give one per position", n.len(), positions.len())));
                    }
                }
                for (j, t) in o.indices.as_deref().unwrap_or_default().iter().enumerate() {
                    let t = t.0;
                    if let Some(&bad) = t.iter().find(|&&k| k as usize >= positions.len()) {
                        let mut path = p("indices");
                        path.push(Seg::Index(j));
                        return Err(d.error(&path, format!("index {bad} out of range: there are {} positions (0 to {})", positions.len(), positions.len().saturating_sub(1))));
                    }
                    let v = t.map(|k| positions[k as usize].vec());
                    let ns = normals.map(|n| t.map(|k| n[k as usize].vec().normalize_or_zero()));
                    add_triangle(&mut b, v, m, e, ns);
                }
            }
            "sphere" => {
                let m = lookup(&names, &p("material"), o.material.as_deref().unwrap_or_default())?;
                let radius = check_length(d, &p("radius"), o.radius.unwrap_or_default().0, "a sphere's radius")?;
                let centre = check_point(d, &p("centre"), o.centre.map(V3::vec).unwrap_or_default())?;
                if centre.abs().max_element() + radius > MAX_LENGTH {
                    return Err(d.error(&p("radius"), format!("the sphere must lie within ±{MAX_LENGTH:e}")));
                }
                b.add(Shape::Sphere { centre, radius, inward: o.inward.unwrap_or(false) }, m, emission.unwrap_or(Vec3A::ZERO), None);
            }
            _ => {
                let file = o.file.as_deref().unwrap_or_default();
                let scale = match o.scale {
                    Some(x) => check_length(d, &p("scale"), x.0, "scale")?,
                    None => 1.0,
                };
                let translate = match o.translate {
                    Some(t) => check_point(d, &p("translate"), t.vec())?,
                    None => Vec3A::ZERO,
                };
                let override_m = match &o.material {
                    Some(mn) => Some(lookup(&names, &p("material"), mn)?),
                    None => None,
                };
                let mut map = BTreeMap::new();
                for (mtl, scene_m) in o.materials.iter().flatten() {
                    let mut mp = p("materials");
                    mp.push(key(mtl));
                    map.insert(mtl.clone(), lookup(&names, &mp, scene_m)?);
                }
                let mesh = Mesh { override_m, map: &map, emission, scale, translate };
                load_obj(d, &p("file"), file, options, &mut b, &mesh)?;
            }
        }
    }

    // Lights.
    let backgrounds = desc.lights.iter().filter(|l| l.kind.as_deref() == Some("background")).count();
    for (i, l) in desc.lights.iter().enumerate() {
        let here = [key("lights"), Seg::Index(i)];
        let p = |k: &str| vec![key("lights"), Seg::Index(i), key(k)];
        let present = [
            ("position", l.position.is_some()),
            ("intensity", l.intensity.is_some()),
            ("direction", l.direction.is_some()),
            ("irradiance", l.irradiance.is_some()),
            ("radiance", l.radiance.is_some()),
        ];
        let t = entry_type(d, &here, "light", l.kind.as_deref(), &present, LIGHT_TYPES)?;
        let get = |v: Option<V3>| v.unwrap_or_default();
        b.lights.push(match t.name {
            "point" => Light::Point {
                position: check_point(d, &p("position"), get(l.position).vec())?,
                intensity: check_colour(d, &p("intensity"), get(l.intensity), "intensity")?,
            },
            "directional" => Light::Directional {
                direction: check_dir(d, &p("direction"), get(l.direction).vec())?,
                irradiance: check_colour(d, &p("irradiance"), get(l.irradiance), "irradiance")?,
            },
            _ => {
                if backgrounds > 1 {
                    return Err(d.error(&here, "only one background light is allowed"));
                }
                Light::Background { radiance: check_colour(d, &p("radiance"), get(l.radiance), "radiance")? }
            }
        });
    }
    Ok(b.build(camera))
}

/// The largest Phong exponent (10⁷: a lobe narrower than 32-bit directions resolve).
pub const MAX_EXPONENT: f32 = 1e7;

/// A Phong exponent: from 0 to [`MAX_EXPONENT`].
fn check_exponent(n: f32) -> Result<(), String> {
    if !(0.0..=MAX_EXPONENT).contains(&n) {
        return Err(format!("the Phong exponent must lie from 0 to {MAX_EXPONENT:e}, got {n}"));
    }
    Ok(())
}

/// An index of refraction: positive, at most 10⁶.
fn check_ior(n: f32) -> Result<(), String> {
    if !(n > 0.0 && n <= 1e6) {
        return Err(format!("an index of refraction must be positive and at most 1e6, got {n}"));
    }
    Ok(())
}

/// Adds a triangle unless it is degenerate (zero area: it has no normal and can never be hit).
fn add_triangle(b: &mut SceneBuilder, v: [Vec3A; 3], m: u32, e: Vec3A, ns: Option<[Vec3A; 3]>) {
    if (v[1] - v[0]).cross(v[2] - v[0]).length_squared() > 0.0 {
        let ns = ns.filter(|n| n.iter().all(|x| x.length_squared() > 0.0));
        b.add(Shape::Triangle { p: v }, m, e, ns);
    }
}

/// Maps an MTL material to a cesta material: `illum` 4, 6, 7 (or a dissolve below 1) → dielectric with
/// `Ni`; `illum` 3, 5 → mirror of `Ks`; a non-zero `Ks` with `Ns` → Phong; otherwise Lambertian `Kd`.
/// The values were checked by [`check_mtl`].
fn mtl_material(file: &str, m: &tobj::Material) -> Material {
    let kd = Vec3A::from(m.diffuse.unwrap_or([0.8; 3]));
    let ks = Vec3A::from(m.specular.unwrap_or([0.0; 3]));
    let model = match mtl_kind(m.illumination_model, m.dissolve, ks, m.shininess) {
        MtlKind::Dielectric => Model::Dielectric { ior: m.optical_density.filter(|&n| n > 0.0).unwrap_or(1.5), ior_outside: 1.0 },
        MtlKind::Mirror => Model::Mirror { reflectance: if ks.max_element() > 0.0 { ks } else { Vec3A::ONE } },
        MtlKind::Phong => Model::Phong { diffuse: kd, specular: ks, exponent: m.shininess.unwrap_or(1.0) },
        MtlKind::Diffuse => Model::Diffuse { albedo: kd },
    };
    let two_sided = matches!(model, Model::Dielectric { .. });
    Material { name: format!("{file}:{}", m.name), model, two_sided }
}

enum MtlKind {
    Dielectric,
    Mirror,
    Phong,
    Diffuse,
}

/// Which model an MTL material's `illum`, `d`, `Ks` and `Ns` select (see [`mtl_material`]).
fn mtl_kind(illum: Option<u8>, dissolve: Option<f32>, ks: Vec3A, shininess: Option<f32>) -> MtlKind {
    let illum = illum.unwrap_or(2);
    if matches!(illum, 4 | 6 | 7) || dissolve.is_some_and(|x| x < 1.0) {
        MtlKind::Dielectric
    } else if matches!(illum, 3 | 5) {
        MtlKind::Mirror
    } else if ks.max_element() > 0.0 && shininess.is_some_and(|n| n > 0.0) {
        MtlKind::Phong
    } else {
        MtlKind::Diffuse
    }
}

/// The largest scene file read (256 MB).
pub const MAX_SCENE_BYTES: u64 = 256 << 20;
/// The largest OBJ file read (4 GB).
pub const MAX_OBJ_BYTES: u64 = 4 << 30;
/// The largest MTL file read (16 MB).
pub const MAX_MTL_BYTES: u64 = 16 << 20;
/// The most `mtllib` lines an OBJ may have (each is read).
pub const MAX_MTLLIBS: usize = 64;

/// The bytes of `path` if it is a regular file of at most `limit` bytes; else why not, in words
/// ("a folder, not a file", "not a regular file: a device, pipe or socket", "no such file", its size
/// against the limit). A pipe or device is never read (nor waited on: it is opened without blocking).
///
/// # Errors
/// As above, or the operating system's reason the file cannot be read.
pub fn read_regular(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let mut open = std::fs::OpenOptions::new();
    open.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        open.custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY);
    }
    let file = open.open(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        _ => e.to_string(),
    })?;
    let meta = file.metadata().map_err(|e| e.to_string())?;
    if meta.is_dir() {
        return Err("it is a folder, not a file".to_string());
    }
    if !meta.is_file() {
        return Err("it is not a regular file (a device, pipe or socket): give a file".to_string());
    }
    let too_large = |n: u64| format!("it is {n} bytes, more than the {limit} bytes allowed");
    if meta.len() > limit {
        return Err(too_large(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

/// Checks the values of an MTL file as strictly as the scene file's: colours are three finite
/// numbers, reflectances (`Kd`, `Ks`, `Ka`, `Tf`) within [0, 1] and, where the material is Phong,
/// `Kd + Ks` at most 1; `Ke` non-negative and at most [`MAX_RADIOMETRIC`]; `Ns` from 0 to
/// [`MAX_EXPONENT`]; `Ni` from 0 to 10⁶, and positive where the material is a dielectric; `d` and
/// `Tr` within [0, 1]; `illum` 0 to 10. Errors name the
/// MTL file, the line, and the field as `material.key`.
fn check_mtl(file: &Path, text: &str) -> Result<(), SceneError> {
    struct Current {
        name: String,
        kd: (Vec3A, usize),
        ks: (Vec3A, usize),
        illum: Option<u8>,
        dissolve: Option<f32>,
        shininess: Option<f32>,
        ior: Option<(f32, usize)>,
    }
    let error = |line: usize, field: String, message: String| SceneError { file: file.to_path_buf(), line: Some(line), column: None, field, message };
    // The Phong rule at the end of each material: diffuse + specular at most 1.
    let finish = |m: &Current| -> Result<(), SceneError> {
        let kind = mtl_kind(m.illum, m.dissolve, m.ks.0, m.shininess);
        if let (MtlKind::Dielectric, Some((ior, line))) = (&kind, m.ior) {
            check_ior(ior).map_err(|why| error(line, format!("{}.Ni", m.name), why))?;
        }
        if matches!(kind, MtlKind::Phong) && (m.kd.0 + m.ks.0).max_element() > 1.0 {
            return Err(error(m.ks.1.max(m.kd.1), format!("{}.Ks", m.name), format!("Kd + Ks must not exceed 1 in any channel (energy conservation), got Kd {:?} and Ks {:?}", m.kd.0.to_array(), m.ks.0.to_array())));
        }
        Ok(())
    };
    let mut current: Option<Current> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let code = raw.split('#').next().unwrap_or("").trim();
        let mut words = code.split_whitespace();
        let Some(k) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        if k == "newmtl" {
            if let Some(m) = &current {
                finish(m)?;
            }
            current = Some(Current { name: args.join(" "), kd: (Vec3A::splat(0.8), 0), ks: (Vec3A::ZERO, 0), illum: None, dissolve: None, shininess: None, ior: None });
            continue;
        }
        let field = format!("{}.{k}", current.as_ref().map_or("(before newmtl)", |m| m.name.as_str()));
        let numbers = |n: usize| -> Result<Vec<f32>, SceneError> {
            let v: Vec<f32> = args.iter().map(|a| a.parse::<f64>().ok().and_then(|x| crate::options::check_f32(x).ok())).collect::<Option<_>>().ok_or_else(|| {
                error(line, field.clone(), format!("`{}`: give {n} finite number{} (each a 32-bit float)", args.join(" "), if n == 1 { "" } else { "s" }))
            })?;
            if v.len() != n {
                return Err(error(line, field.clone(), format!("{} values where {n} are needed", v.len())));
            }
            Ok(v)
        };
        let within = |v: &[f32], lo: f32, hi: f32, what: &str| -> Result<(), SceneError> {
            if v.iter().any(|x| !(lo..=hi).contains(x)) {
                return Err(error(line, field.clone(), format!("{what} must lie from {lo} to {}, got {v:?}", show(f64::from(hi)))));
            }
            Ok(())
        };
        match k {
            "Kd" | "Ks" | "Ka" | "Tf" => {
                let v = numbers(3)?;
                within(&v, 0.0, 1.0, "a reflectance (energy conservation)")?;
                if let Some(m) = current.as_mut() {
                    let v = (Vec3A::from_slice(&v), line);
                    match k {
                        "Kd" => m.kd = v,
                        "Ks" => m.ks = v,
                        _ => {}
                    }
                }
            }
            "Ke" => within(&numbers(3)?, 0.0, MAX_RADIOMETRIC, "emitted radiance")?,
            "Ns" => {
                let v = numbers(1)?;
                within(&v, 0.0, MAX_EXPONENT, "the Phong exponent")?;
                if let Some(m) = current.as_mut() {
                    m.shininess = Some(v[0]);
                }
            }
            "Ni" => {
                // Exporters write `Ni 0` on materials that do not refract: only a dielectric's
                // must be an index of refraction (checked at the material's end).
                let v = numbers(1)?;
                within(&v, 0.0, 1e6, "an index of refraction")?;
                if let Some(m) = current.as_mut() {
                    m.ior = Some((v[0], line));
                }
            }
            "d" | "Tr" => {
                let v = numbers(1)?;
                within(&v, 0.0, 1.0, "a dissolve")?;
                // Only `d` selects a dielectric (the MTL reader ignores `Tr`).
                if let (Some(m), "d") = (current.as_mut(), k) {
                    m.dissolve = Some(v[0]);
                }
            }
            "illum" => {
                let n = args.first().and_then(|a| a.parse::<u8>().ok()).filter(|&n| n <= 10 && args.len() == 1);
                let Some(n) = n else {
                    return Err(error(line, field, format!("`{}`: give an illumination model, a whole number from 0 to 10", args.join(" "))));
                };
                if let Some(m) = current.as_mut() {
                    m.illum = Some(n);
                }
            }
            _ => {}
        }
    }
    if let Some(m) = &current {
        finish(m)?;
    }
    Ok(())
}

/// How an OBJ's triangles enter the scene (the `[[objects]]` entry's fields).
struct Mesh<'a> {
    override_m: Option<u32>,
    map: &'a BTreeMap<String, u32>,
    emission: Option<Vec3A>,
    scale: f32,
    translate: Vec3A,
}

/// `name`, relative to `base`, as a canonical path, checked to lie in the scene file's folder
/// (unless `options.allow_outside`).
fn resolve(d: &Doc, field: &[Seg], base: &Path, name: &str, what: &str, options: LoadOptions) -> Result<PathBuf, SceneError> {
    let path = base.join(name);
    let canonical = std::fs::canonicalize(&path).map_err(|e| {
        let why = if e.kind() == std::io::ErrorKind::NotFound { "no such file".to_string() } else { e.to_string() };
        d.error(field, format!("cannot open the {what} {}: {why}", path.display()))
    })?;
    if !options.allow_outside {
        let dir = scene_dir(d.file);
        let root = std::fs::canonicalize(&dir).unwrap_or(dir);
        if !canonical.starts_with(&root) {
            return Err(d.error(
                field,
                format!("the {what} {} is outside the scene's folder {}: a scene may read only files in its own folder or below (run with --allow-outside-meshes to allow it)", path.display(), root.display()),
            ));
        }
    }
    Ok(canonical)
}

/// The folder a scene file's relative paths start from.
fn scene_dir(file: &Path) -> PathBuf {
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn load_obj(d: &Doc, field: &[Seg], name: &str, options: LoadOptions, b: &mut SceneBuilder, mesh_desc: &Mesh) -> Result<(), SceneError> {
    let path = resolve(d, field, &scene_dir(d.file), name, "OBJ file", options)?;
    let shown = scene_dir(d.file).join(name);
    let bytes = read_regular(&path, MAX_OBJ_BYTES).map_err(|why| d.error(field, format!("cannot read the OBJ file {}: {why}", shown.display())))?;
    let obj_dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    // The MTL files the OBJ names: resolved and checked like the OBJ, read bounded, their values
    // validated with their lines (tobj's own errors have none).
    // With `material` given the MTL files are not read at all.
    let mtl_error: std::cell::RefCell<Option<SceneError>> = std::cell::RefCell::new(None);
    let mtllibs = std::cell::Cell::new(0usize);
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let loaded = tobj::load_obj_buf(&mut std::io::BufReader::new(&bytes[..]), &opts, |mtl: &Path| {
        let fail = |e: SceneError| {
            mtl_error.borrow_mut().get_or_insert(e);
            Err(tobj::LoadError::OpenFileFailed)
        };
        // Under a `material` override an MTL that is missing or unusable is ignored (only its
        // `Ke` would be used); one outside the scene's folder is refused all the same.
        let tolerated = mesh_desc.override_m.is_some();
        if mtl_error.borrow().is_some() {
            return Err(tobj::LoadError::OpenFileFailed);
        }
        mtllibs.set(mtllibs.get() + 1);
        if mtllibs.get() > MAX_MTLLIBS {
            return fail(d.error(field, format!("{} names more than {MAX_MTLLIBS} MTL files (`mtllib` lines)", shown.display())));
        }
        let mtl_name = mtl.to_string_lossy();
        let shown_mtl = shown.parent().unwrap_or(Path::new(".")).join(mtl);
        let mtl_path = match resolve(d, field, &obj_dir, &mtl_name, "MTL file", options) {
            Ok(p) => p,
            Err(_) if tolerated && std::fs::canonicalize(obj_dir.join(mtl)).is_err() => return Err(tobj::LoadError::OpenFileFailed),
            Err(e) => return fail(e),
        };
        let text = match read_regular(&mtl_path, MAX_MTL_BYTES).and_then(|b| String::from_utf8(b).map_err(|_| "it is not UTF-8 text".to_string())) {
            Ok(t) => t,
            Err(_) if tolerated => return Err(tobj::LoadError::OpenFileFailed),
            Err(why) => return fail(d.error(field, format!("cannot read the MTL file {}: {why}", shown_mtl.display()))),
        };
        if let Err(e) = check_mtl(&shown_mtl, &text) {
            return if tolerated { Err(tobj::LoadError::OpenFileFailed) } else { fail(e) };
        }
        tobj::load_mtl_buf(&mut std::io::BufReader::new(text.as_bytes()))
    });
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    let (models, mtls) = loaded.map_err(|e| d.error(field, format!("cannot read the OBJ file {}: {e}", shown.display())))?;
    let override_m = mesh_desc.override_m;
    let mtls = match mtls {
        Ok(m) => m,
        Err(e) if override_m.is_none() => {
            return Err(d.error(field, format!("cannot read the MTL of {}: {e}; give `material` to override it", shown.display())))
        }
        Err(_) => Vec::new(),
    };
    if models.iter().all(|m| m.mesh.indices.is_empty()) {
        return Err(d.error(field, format!("{} holds no faces (no `v` and `f` lines): is it an OBJ file?", shown.display())));
    }
    let stem = path.file_name().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let mut mtl_index: BTreeMap<usize, u32> = BTreeMap::new();
    for mesh_model in &models {
        let mesh = &mesh_model.mesh;
        let m = match override_m {
            Some(m) => m,
            None => match mesh.material_id {
                Some(id) if id < mtls.len() => {
                    if let Some(&m) = mesh_desc.map.get(&mtls[id].name) {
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
                    return Err(d.error(field, format!("mesh `{}` in {} has no material: give `material` in the scene file", mesh_model.name, shown.display())))
                }
            },
        };
        let e = mesh_desc.emission.unwrap_or_else(|| {
            mesh.material_id.and_then(|id| mtls.get(id)).and_then(|mt| mt.emissive).map_or(Vec3A::ZERO, Vec3A::from)
        });
        let pos = |k: u32| Vec3A::from_slice(&mesh.positions[3 * k as usize..3 * k as usize + 3]) * mesh_desc.scale + mesh_desc.translate;
        let has_n = mesh.normals.len() == mesh.positions.len();
        let nor = |k: u32| Vec3A::from_slice(&mesh.normals[3 * k as usize..3 * k as usize + 3]).normalize_or_zero();
        for t in mesh.indices.chunks_exact(3) {
            let v = [pos(t[0]), pos(t[1]), pos(t[2])];
            if v.iter().any(|x| !(x.is_finite() && x.abs().max_element() <= MAX_LENGTH)) {
                return Err(d.error(
                    field,
                    format!("{}: a vertex of mesh `{}` is not finite or lies beyond ±{MAX_LENGTH:e} (after `scale` and `translate`)", shown.display(), mesh_model.name),
                ));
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
