//! Parsing a spec: the TOML deserializers of the axis values (with messages that say what is
//! accepted), the line and dotted field path of a parse error, the size-limited file read and
//! [`Spec::from_toml_str`].

use super::{Spec, SpecError};
use rollnash_scenarios::practical::MAX_DELAY_SAMPLES;
use serde::Deserialize;
use serde::de::{self, Visitor};
use std::fmt;

/// What a seed field accepts (messages).
const SEED_EXPECTED: &str = "a seed: an integer >= 0";

/// A number written as a TOML integer or float.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Num(f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number (an integer or a float, e.g. 1 or 0.5)")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num, E> {
                Ok(Num(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// A seed (an integer >= 0), with a message that says so.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Seed(pub(super) u64);

impl<'de> Deserialize<'de> for Seed {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Seed;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(SEED_EXPECTED)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Seed, E> {
                u64::try_from(v)
                    .map(Seed)
                    .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Seed, E> {
                Ok(Seed(v))
            }
        }
        d.deserialize_any(V)
    }
}

pub(super) fn de_f64_list<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<f64>>, D::Error> {
    let v: Option<Vec<Num>> = Option::deserialize(d)?;
    Ok(v.map(|v| v.into_iter().map(|n| n.0).collect()))
}

pub(super) fn de_f64<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Num::deserialize(d)?.0)
}

pub(super) fn de_seed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    Ok(Seed::deserialize(d)?.0)
}

pub(super) fn de_count<'de, D: serde::Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    // Counts above usize (64-bit: never) saturate; the limit check then names the value.
    Ok(usize::try_from(Seed::deserialize(d)?.0).unwrap_or(usize::MAX))
}

/// What a drone field holds, for the parser's message.
#[derive(Clone, Copy)]
enum DroneField {
    /// A drone count N (the `drones` axis).
    Count,
    /// A 1-based drone number (a member of a coalition).
    Number,
}

/// An integer >= 0 for a drone field; its range is checked by [`Spec::validate`], which names the
/// field, the value and the limit.
struct DroneVisitor(DroneField);

impl Visitor<'_> for DroneVisitor {
    type Value = usize;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let max = rollnash_model::MAX_DRONES;
        match self.0 {
            DroneField::Count => write!(f, "a drone count: an integer in 2..={max}"),
            DroneField::Number => write!(f, "a drone number: an integer in 1..={max}"),
        }
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<usize, E> {
        u64::try_from(v)
            .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            .and_then(|v| self.visit_u64(v))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<usize, E> {
        // Above usize (64-bit: never) saturates; the range check then names the value.
        Ok(usize::try_from(v).unwrap_or(usize::MAX))
    }
}

/// A communication delay (control samples) of the `delay` axis; its limit is checked by
/// [`Spec::validate`], which names the field, the value and the limit.
struct Delay(usize);

impl<'de> Deserialize<'de> for Delay {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = usize;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(
                    f,
                    "a delay in control samples: an integer in 0..={MAX_DELAY_SAMPLES}"
                )
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<usize, E> {
                u64::try_from(v)
                    .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
                    .and_then(|v| self.visit_u64(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<usize, E> {
                // Above usize (64-bit: never) saturates; the limit check then names the value.
                Ok(usize::try_from(v).unwrap_or(usize::MAX))
            }
        }
        d.deserialize_any(V).map(Delay)
    }
}

pub(super) fn de_delays<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<usize>>, D::Error> {
    let v: Option<Vec<Delay>> = Option::deserialize(d)?;
    Ok(v.map(|v| v.into_iter().map(|n| n.0).collect()))
}

/// A drone count N of the `drones` axis.
struct DroneCount(usize);

impl<'de> Deserialize<'de> for DroneCount {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(DroneVisitor(DroneField::Count))
            .map(DroneCount)
    }
}

/// A 1-based drone number in a coalition.
struct DroneNumber(usize);

impl<'de> Deserialize<'de> for DroneNumber {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(DroneVisitor(DroneField::Number))
            .map(DroneNumber)
    }
}

pub(super) fn de_drones<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<usize>>, D::Error> {
    let v: Option<Vec<DroneCount>> = Option::deserialize(d)?;
    Ok(v.map(|v| v.into_iter().map(|n| n.0).collect()))
}

/// A list of coalition structures: each structure a list of coalitions, each a list of drones.
type Structures = Vec<Vec<Vec<usize>>>;

pub(super) fn de_coalitions<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<Structures>, D::Error> {
    let v: Option<Vec<Vec<Vec<DroneNumber>>>> = Option::deserialize(d)?;
    Ok(v.map(|v| {
        v.into_iter()
            .map(|s| {
                s.into_iter()
                    .map(|c| c.into_iter().map(|n| n.0).collect())
                    .collect()
            })
            .collect()
    }))
}

/// Whether the spec text sets `summary.ratio` itself (its value was parsed with the spec).
fn ratio_given(text: &str) -> bool {
    #[derive(Deserialize)]
    struct Probe {
        #[serde(default)]
        summary: Option<SummaryProbe>,
    }
    #[derive(Deserialize)]
    struct SummaryProbe {
        #[serde(default)]
        ratio: Option<de::IgnoredAny>,
    }
    toml::from_str::<Probe>(text)
        .ok()
        .and_then(|p| p.summary)
        .is_some_and(|s| s.ratio.is_some())
}
/// 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    text.as_bytes()
        .iter()
        .take(at)
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The dotted path of the deepest key or value of the TOML document `text` whose span contains
/// `span` (empty when the document does not parse or nothing contains it). Every node is
/// searched: a table's span is only its header, so a parent need not contain its children.
fn path_at(text: &str, span: std::ops::Range<usize>) -> String {
    use toml::de::{DeTable, DeValue};
    type Found = Option<(usize, String)>;
    struct Search {
        span: std::ops::Range<usize>,
        best: Found,
    }
    impl Search {
        fn hit(&mut self, s: std::ops::Range<usize>, depth: usize, path: &str) {
            if s.start <= self.span.start
                && self.span.end <= s.end
                && self.best.as_ref().is_none_or(|(d, _)| depth > *d)
            {
                self.best = Some((depth, path.to_string()));
            }
        }
        fn table(&mut self, t: &DeTable<'_>, depth: usize, path: &str) {
            for (k, v) in t.iter() {
                let p = if path.is_empty() {
                    k.get_ref().to_string()
                } else {
                    format!("{path}.{}", k.get_ref())
                };
                self.hit(k.span(), depth + 1, &p);
                self.hit(v.span(), depth + 1, &p);
                self.value(v.get_ref(), depth + 1, &p);
            }
        }
        fn value(&mut self, v: &DeValue<'_>, depth: usize, path: &str) {
            match v {
                DeValue::Table(t) => self.table(t, depth, path),
                DeValue::Array(a) => {
                    for (i, e) in a.iter().enumerate() {
                        let p = format!("{path}[{i}]");
                        self.hit(e.span(), depth + 1, &p);
                        self.value(e.get_ref(), depth + 1, &p);
                    }
                }
                _ => {}
            }
        }
    }
    if span.is_empty() {
        // An empty span (a missing top-level field) locates nothing.
        return String::new();
    }
    let mut s = Search { span, best: None };
    if let Ok(doc) = DeTable::parse(text) {
        s.table(doc.get_ref(), 0, "");
    }
    s.best.map(|(_, p)| p).unwrap_or_default()
}

/// Reads a spec file of at most [`MAX_SPEC_BYTES`](crate::limits::MAX_SPEC_BYTES) bytes (the size
/// is checked before the file is read).
pub fn read_file(path: &std::path::Path) -> Result<String, SpecError> {
    use crate::limits::MAX_SPEC_BYTES;
    rollnash_infile::read_text(path, MAX_SPEC_BYTES).map_err(|e| match e {
        rollnash_infile::ReadError::Io { path, source } => SpecError::Io { path, source },
        source => SpecError::Read { source },
    })
}

impl Spec {
    /// Parses and validates spec text (no file access); errors name `origin`, the line (for
    /// parse errors) and the dotted field path.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Spec, SpecError> {
        let spec: Spec = toml::from_str(text).map_err(|e| {
            let (line, field) = match e.span() {
                Some(s) if !s.is_empty() => (Some(line_of(text, s.start)), path_at(text, s)),
                _ => (None, String::new()),
            };
            SpecError::Parse {
                origin: origin.to_string(),
                line,
                field,
                message: e.message().trim().to_string(),
            }
        })?;
        spec.validate().map_err(|e| e.in_origin(origin))?;
        if ratio_given(text) {
            spec.check_ratio_run().map_err(|e| e.in_origin(origin))?;
        }
        Ok(spec)
    }
}
