//! The options an algorithm declares for itself.
//!
//! The engine knows no chapter's options. Each algorithm lists the options it reads
//! ([`AlgorithmEntry::options`](crate::render::AlgorithmEntry)): its flags, their defaults and
//! help, declared next to its code as [`OptionSpec`] constants. The command line collects them from
//! the algorithm list and hands what was given to the algorithm as [`Options`] (name → text); the
//! algorithm parses them itself ([`Options::value`], [`Options::flag`]) and checks them, so the
//! default of an option is written once, in its spec, and an error names the option and its value.
//!
//! An option several algorithms share (the photon count of chapters 6 and 7, the merging radius of
//! chapters 9 and 10) is declared once, by the chapter that introduces it, and listed by the
//! others.

use std::collections::BTreeMap;

/// One command-line option of an algorithm: `--name VALUE` or the flag `--name`.
#[derive(Debug, PartialEq, Eq)]
pub struct OptionSpec {
    /// The long name without the dashes (`k` for `--k`).
    pub name: &'static str,
    /// The value's placeholder in the help (`N`, `F`, `S,T`), or `None` for a flag.
    pub value: Option<&'static str>,
    /// The default value, as it would be typed; `None` for flags and for options that are off
    /// unless given.
    pub default: Option<&'static str>,
    /// One line of help.
    pub help: &'static str,
}

impl OptionSpec {
    /// Whether the option is a flag (takes no value).
    #[must_use]
    pub fn is_flag(&self) -> bool {
        self.value.is_none()
    }
}

/// The options given to an algorithm, by name: the text of each value, and the flags set. What
/// is not given takes its spec's default when read.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Options {
    values: BTreeMap<String, String>,
}

impl Options {
    /// No option given: every option at its default.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// With `--name value`.
    #[must_use]
    pub fn with(mut self, name: &str, value: impl ToString) -> Self {
        self.set(name, value);
        self
    }

    /// With the flag `--name`.
    #[must_use]
    pub fn with_flag(self, name: &str) -> Self {
        self.with(name, "")
    }

    /// Sets `--name value` (or the flag, with an empty value).
    pub fn set(&mut self, name: &str, value: impl ToString) {
        self.values.insert(name.to_string(), value.to_string());
    }

    /// Whether `--name` was given.
    #[must_use]
    pub fn given(&self, name: &str) -> bool {
        self.values.contains_key(name)
    }

    /// The names given, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.values.keys().map(String::as_str)
    }

    /// The text given for `spec`, else its default.
    #[must_use]
    pub fn text(&self, spec: &OptionSpec) -> Option<&str> {
        self.values.get(spec.name).map(String::as_str).or(spec.default)
    }

    /// Whether the flag `spec` is set.
    #[must_use]
    pub fn flag(&self, spec: &OptionSpec) -> bool {
        debug_assert!(spec.is_flag(), "--{} takes a value", spec.name);
        self.given(spec.name)
    }

    /// The value of `spec` parsed as a `T` (the given text, else the default), or `None` if neither
    /// exists.
    ///
    /// # Errors
    /// A text that does not parse, or a number its type cannot hold, named with its option and the
    /// text as typed: "`--k x`: not a valid whole number", "`--cone 1e39`: too large …".
    pub fn value<T: Kind>(&self, spec: &OptionSpec) -> Result<Option<T>, String> {
        let Some(text) = self.text(spec) else { return Ok(None) };
        T::parse_text(text.trim()).map(Some).map_err(|why| format!("--{} {text}: {why}", spec.name))
    }

    /// The value of an option that has a default.
    ///
    /// # Errors
    /// As [`Options::value`].
    pub fn get<T: Kind>(&self, spec: &OptionSpec) -> Result<T, String> {
        debug_assert!(spec.default.is_some(), "--{} has no default", spec.name);
        self.value(spec)?.ok_or_else(|| format!("--{}: give a value", spec.name))
    }

    /// Only the options given that are among `specs` (for handing one bag to several algorithms).
    #[must_use]
    pub fn restricted(&self, specs: &[&OptionSpec]) -> Options {
        Options { values: self.values.iter().filter(|(k, _)| specs.iter().any(|s| s.name == k.as_str())).map(|(k, v)| (k.clone(), v.clone())).collect() }
    }

    /// Checks that every option given is one of `specs` (the algorithm `algo`'s).
    ///
    /// # Errors
    /// Names the first option the algorithm does not read, and the ones it does.
    pub fn only(&self, algo: &str, specs: &[&OptionSpec]) -> Result<(), String> {
        for name in self.names() {
            if !specs.iter().any(|s| s.name == name) {
                let valid: Vec<String> = specs.iter().map(|s| format!("--{}", s.name)).collect();
                let valid = if valid.is_empty() { "none".to_string() } else { valid.join(", ") };
                return Err(format!("--{name}: not an option of `{algo}` (its options: {valid})"));
            }
        }
        Ok(())
    }
}

/// A type an option's value is read as: how its text is parsed and checked, and what it is
/// called when the text does not fit.
pub trait Kind: Sized {
    /// Parses `text`; on failure, why (without the option's name).
    ///
    /// # Errors
    /// A text that is not such a value, or a number outside the type's range.
    fn parse_text(text: &str) -> Result<Self, String>;
}

/// Whole numbers: the text as typed, and the largest value, in the message.
fn whole<T: TryFrom<u128>>(text: &str, max: u128) -> Result<T, String> {
    let digits = text.strip_prefix('+').unwrap_or(text);
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return Err(format!("not a valid whole number (0 to {max})"));
    }
    match digits.parse::<u128>() {
        Ok(v) if v <= max => T::try_from(v).map_err(|_| format!("too large: give at most {max}")),
        _ => Err(format!("too large: give at most {max}")),
    }
}

impl Kind for u32 {
    fn parse_text(text: &str) -> Result<Self, String> {
        whole(text, u128::from(u32::MAX))
    }
}

impl Kind for u64 {
    fn parse_text(text: &str) -> Result<Self, String> {
        whole(text, u128::from(u64::MAX))
    }
}

impl Kind for usize {
    fn parse_text(text: &str) -> Result<Self, String> {
        whole(text, usize::MAX as u128)
    }
}

/// A number the renderer computes with in 32 bits: finite, and neither so large that it becomes
/// infinite nor so small (but not zero) that it becomes 0 or loses its precision in an `f32`.
impl Kind for f32 {
    fn parse_text(text: &str) -> Result<Self, String> {
        let x: f64 = text.parse().map_err(|_| "not a number".to_string())?;
        check_f32(x)?;
        // The value itself rounded once, from the text (as `str::parse::<f32>` always did).
        text.parse::<f32>().map_err(|_| "not a number".to_string())
    }
}

/// `x` as an `f32`, if it is one a render can use.
///
/// # Errors
/// Non-finite, beyond ±3.4e38 (infinite as an `f32`), or non-zero below 1.2e-38 (0 or
/// denormal as an `f32`), saying which.
pub fn check_f32(x: f64) -> Result<f32, String> {
    if !x.is_finite() {
        return Err("not a finite number".to_string());
    }
    if x.abs() > f64::from(f32::MAX) {
        return Err(format!("too large for a 32-bit float (at most {:e}): it would become infinite", f32::MAX));
    }
    if x != 0.0 && x.abs() < f64::from(f32::MIN_POSITIVE) {
        return Err(format!("too small for a 32-bit float (non-zero values from {:e}): it would become 0", f32::MIN_POSITIVE));
    }
    Ok(x as f32)
}

impl Kind for String {
    fn parse_text(text: &str) -> Result<Self, String> {
        Ok(text.to_string())
    }
}

/// `Err(message)` unless `ok`: for an algorithm's checks of its options.
///
/// # Errors
/// `message` when `ok` is false.
pub fn require(ok: bool, message: impl FnOnce() -> String) -> Result<(), String> {
    if ok { Ok(()) } else { Err(message()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: OptionSpec = OptionSpec { name: "k", value: Some("N"), default: Some("50"), help: "photons per estimate" };
    const CONE: OptionSpec = OptionSpec { name: "cone", value: Some("K"), default: None, help: "cone filter" };
    const KD: OptionSpec = OptionSpec { name: "kd-tree", value: None, default: None, help: "the kd-tree" };

    #[test]
    fn defaults_given_values_and_errors() {
        let o = Options::new();
        assert_eq!(o.get::<usize>(&K), Ok(50));
        assert_eq!(o.value::<f32>(&CONE), Ok(None));
        assert!(!o.flag(&KD));
        let o = Options::new().with("k", 7).with("cone", "1.5").with_flag("kd-tree");
        assert_eq!(o.get::<usize>(&K), Ok(7));
        assert_eq!(o.value::<f32>(&CONE), Ok(Some(1.5)));
        assert!(o.flag(&KD));
        let bad = Options::new().with("k", "x");
        assert_eq!(bad.get::<usize>(&K), Err(format!("--k x: not a valid whole number (0 to {})", usize::MAX)));
        let huge = Options::new().with("k", "99999999999999999999999").with("cone", "1e39");
        assert!(huge.get::<usize>(&K).unwrap_err().starts_with("--k 99999999999999999999999: too large: give at most"));
        assert!(huge.get::<u32>(&K).unwrap_err().ends_with("give at most 4294967295"));
        assert!(huge.value::<f32>(&CONE).unwrap_err().starts_with("--cone 1e39: too large for a 32-bit float"));
        let tiny = Options::new().with("cone", "1e-40");
        assert!(tiny.value::<f32>(&CONE).unwrap_err().contains("too small"));
        assert_eq!(Options::new().with("cone", "nan").value::<f32>(&CONE), Err("--cone nan: not a finite number".to_string()));
        assert_eq!(Options::new().with("cone", "-0").value::<f32>(&CONE), Ok(Some(-0.0)));
        assert!(o.only("pm", &[&K, &CONE, &KD]).is_ok());
        let e = o.only("pt", &[&K]).unwrap_err();
        assert!(e.starts_with("--cone: not an option of `pt`"), "{e}");
    }
}
