//! An object's shape keys as its shape's parser reads them: typed, checked
//! and located. Each shape's `def::parse` reads only the keys its
//! [`ShapeDef::keys`](super::ShapeDef::keys) lists (validation has already
//! refused any other), and every error points at the offending value.

use std::ops::Range;

use glam::DVec3;
use toml::Spanned;

use crate::error::SceneError;

/// A key's value as read, with the span of the value in the scene file.
pub type Located<T> = Option<(T, Range<usize>)>;

/// The shape keys of one object, with what errors need to point at them.
pub struct ShapeArgs<'a> {
    /// The object's label in messages (`object 3`, or its `name`).
    pub label: &'a str,
    /// The keys beyond the common ones, as written, with their value spans.
    pub keys: &'a [(String, Spanned<toml::Value>)],
    /// The span of the whole object, for errors about a missing key.
    pub span: Range<usize>,
    /// Makes the located error of a message at a span of the scene file.
    pub locate: &'a dyn Fn(Range<usize>, String) -> SceneError,
}

/// The name of a TOML value's type, for messages.
fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// A TOML number as f64 (integers are numbers too).
fn as_number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// A TOML point `[x, y, z]`.
fn as_point(v: &toml::Value) -> Option<[f64; 3]> {
    match v {
        toml::Value::Array(c) => c.iter().map(as_number).collect::<Option<Vec<f64>>>()?.try_into().ok(),
        _ => None,
    }
}

/// A TOML array of points `[x, y, z]`, of any length.
fn as_points(v: &toml::Value) -> Option<Vec<[f64; 3]>> {
    match v {
        toml::Value::Array(items) => items.iter().map(as_point).collect(),
        _ => None,
    }
}

impl ShapeArgs<'_> {
    /// The error `message` at `span`.
    pub fn err<T>(&self, span: Range<usize>, message: impl Into<String>) -> Result<T, SceneError> {
        Err((self.locate)(span, message.into()))
    }

    /// The value of `key` with its span, if the object has it.
    pub fn get(&self, key: &str) -> Option<&Spanned<toml::Value>> {
        self.keys.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// The span of `key`'s value, if present.
    pub fn span_of(&self, key: &str) -> Option<Range<usize>> {
        self.get(key).map(|v| v.span())
    }

    /// The span of the first present key of `keys`, else the object's.
    pub fn span_of_any(&self, keys: &[&str]) -> Range<usize> {
        keys.iter().find_map(|k| self.span_of(k)).unwrap_or_else(|| self.span.clone())
    }

    /// A wrong-type error for `key`.
    fn expected<T>(&self, key: &str, v: &Spanned<toml::Value>, what: &str) -> Result<T, SceneError> {
        self.err(v.span(), format!("{}: `{key}` must be {what}, not {}", self.label, type_name(v.get_ref())))
    }

    /// `key` as a number, if present.
    pub fn float(&self, key: &str) -> Result<Located<f64>, SceneError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        match as_number(v.get_ref()) {
            Some(x) => Ok(Some((x, v.span()))),
            None => self.expected(key, v, "a number"),
        }
    }

    /// `key` as an integer, if present.
    pub fn integer(&self, key: &str) -> Result<Located<i64>, SceneError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        match v.get_ref() {
            toml::Value::Integer(i) => Ok(Some((*i, v.span()))),
            _ => self.expected(key, v, "an integer"),
        }
    }

    /// `key` as a boolean, `false` when absent.
    pub fn flag(&self, key: &str) -> Result<bool, SceneError> {
        let Some(v) = self.get(key) else { return Ok(false) };
        match v.get_ref() {
            toml::Value::Boolean(b) => Ok(*b),
            _ => self.expected(key, v, "true or false"),
        }
    }

    /// `key` as an array of `N` numbers, if present.
    pub fn numbers<const N: usize>(&self, key: &str) -> Result<Located<[f64; N]>, SceneError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let what = format!("an array of {N} numbers");
        let toml::Value::Array(items) = v.get_ref() else { return self.expected(key, v, &what) };
        let numbers: Option<Vec<f64>> = items.iter().map(as_number).collect();
        match numbers.and_then(|n| <[f64; N]>::try_from(n).ok()) {
            Some(a) => Ok(Some((a, v.span()))),
            None => self.err(v.span(), format!("{}: `{key}` must be {what}", self.label)),
        }
    }

    /// `key` as an array of `N` points `[x, y, z]`, if present.
    pub fn points<const N: usize>(&self, key: &str) -> Result<Located<[[f64; 3]; N]>, SceneError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let what = format!("an array of {N} points [x, y, z]");
        let toml::Value::Array(_) = v.get_ref() else { return self.expected(key, v, &what) };
        match as_points(v.get_ref()).and_then(|p| <[[f64; 3]; N]>::try_from(p).ok()) {
            Some(a) => Ok(Some((a, v.span()))),
            None => self.err(v.span(), format!("{}: `{key}` must be {what}", self.label)),
        }
    }

    /// `key` as an array of points `[x, y, z]` of any length, if present.
    pub fn point_list(&self, key: &str) -> Result<Located<Vec<[f64; 3]>>, SceneError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let what = "an array of points [x, y, z]";
        let toml::Value::Array(_) = v.get_ref() else { return self.expected(key, v, what) };
        match as_points(v.get_ref()) {
            Some(a) => Ok(Some((a, v.span()))),
            None => self.err(v.span(), format!("{}: `{key}` must be {what}", self.label)),
        }
    }

    /// `key` as an array of arrays of points `[x, y, z]`, each of any
    /// length, if present.
    pub fn point_lists(&self, key: &str) -> Result<Located<Vec<Vec<[f64; 3]>>>, SceneError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let what = "an array of arrays of points [[x, y, z], ...]";
        let toml::Value::Array(items) = v.get_ref() else { return self.expected(key, v, what) };
        match items.iter().map(as_points).collect() {
            Some(a) => Ok(Some((a, v.span()))),
            None => self.err(v.span(), format!("{}: `{key}` must be {what}", self.label)),
        }
    }

    /// `key` as an array of arrays of `N` numbers each (`[[r, y], ...]`,
    /// the 2D points of a profile, for `N = 2`), of any length, if present.
    pub fn number_lists<const N: usize>(&self, key: &str) -> Result<Located<Vec<[f64; N]>>, SceneError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let what = format!("an array of arrays of {N} numbers");
        let toml::Value::Array(items) = v.get_ref() else { return self.expected(key, v, &what) };
        let vector = |item: &toml::Value| match item {
            toml::Value::Array(c) => c.iter().map(as_number).collect::<Option<Vec<f64>>>()?.try_into().ok(),
            _ => None,
        };
        match items.iter().map(vector).collect::<Option<Vec<[f64; N]>>>() {
            Some(a) => Ok(Some((a, v.span()))),
            None => match items.iter().position(|item| vector(item).is_none()) {
                Some(i) => self.err(v.span(), format!("{}: `{key}` must be {what}: {key}[{i}] is not", self.label)),
                None => self.err(v.span(), format!("{}: `{key}` must be {what}", self.label)),
            },
        }
    }

    /// `key` as one of the strings `options`: its index, if present.
    pub fn choice(&self, key: &str, options: &[&str]) -> Result<Located<usize>, SceneError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let quoted: Vec<String> = options.iter().map(|o| format!("\"{o}\"")).collect();
        let what = format!("one of {}", quoted.join(", "));
        let toml::Value::String(text) = v.get_ref() else { return self.expected(key, v, &what) };
        match options.iter().position(|o| o == text) {
            Some(i) => Ok(Some((i, v.span()))),
            None => self.err(v.span(), format!("{}: `{key}` must be {what}, not \"{text}\"", self.label)),
        }
    }

    /// A point key that must be finite, or `default` when absent.
    pub fn point(&self, key: &str, default: DVec3) -> Result<DVec3, SceneError> {
        match self.numbers::<3>(key)? {
            Some((p, span)) => {
                let d = DVec3::from(p);
                if !d.is_finite() {
                    return self.err(span, format!("{key} must be finite"));
                }
                Ok(d)
            }
            None => Ok(default),
        }
    }

    /// A number key in `[lo, hi]` (`hi` may be infinite), or `default`.
    pub fn number(&self, key: &str, default: f64, lo: f64, hi: f64) -> Result<f64, SceneError> {
        let Some((x, span)) = self.float(key)? else { return Ok(default) };
        if !x.is_finite() || x < lo || x > hi {
            let range = if hi.is_infinite() { format!("at least {lo}") } else { format!("between {lo} and {hi}") };
            return self.err(span, format!("{key} must be {range}, not {x}"));
        }
        Ok(x)
    }

    /// A positive number key, or `default` when absent.
    pub fn positive(&self, key: &str, default: f64) -> Result<f64, SceneError> {
        let Some((x, span)) = self.float(key)? else { return Ok(default) };
        if !(x.is_finite() && x > 0.0) {
            return self.err(span, format!("{}: {key} must be positive, not {x}", self.label));
        }
        Ok(x)
    }

    /// A direction key made unit length, or +y when absent.
    pub fn unit(&self, key: &str) -> Result<DVec3, SceneError> {
        let Some(span) = self.span_of(key) else { return Ok(DVec3::Y) };
        let d = self.point(key, DVec3::Y)?;
        if d.length() < 1e-12 {
            return self.err(span, format!("{}: {key} must not be zero", self.label));
        }
        Ok(d.normalize())
    }

    /// The axis of a cylinder or cone: `base` and `cap`, which must differ.
    pub fn axis(&self) -> Result<(DVec3, DVec3), SceneError> {
        let base = self.point("base", DVec3::ZERO)?;
        let cap = self.point("cap", DVec3::Y)?;
        if (cap - base).length() < 1e-12 {
            return self.err(self.span_of_any(&["cap", "base"]), format!("{}: cap must differ from base", self.label));
        }
        Ok((base, cap))
    }
}
