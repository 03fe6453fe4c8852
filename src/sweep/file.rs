//! The sweep file as written, read by serde over the toml_read tree: each value's own type checks
//! it in one pass, so its errors carry the key's path and line.

use crate::toml_read::{Entries, Finite};
use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;
use toml::Value;

/// The sweep file as written; the sections whose keys are data (varied paths, metric names) keep
/// them in file order.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepFile {
    pub(super) base: String,
    #[serde(default)]
    pub(super) vary: Entries<Values>,
    #[serde(default)]
    pub(super) zip: Entries<Vec<Value>>,
    #[serde(default)]
    pub(super) sample: Sample,
    /// Read by [`super::metrics::parse`] from the tree, where each metric's keys find their lines.
    #[serde(default, rename = "metrics")]
    _metrics: Option<serde::de::IgnoredAny>,
    pub(super) plot: Option<Value>,
}

/// A `[vary]` entry: a list of values, or `{ linspace = [a, b, n] }` / `{ logspace = [a, b, n] }`.
pub(super) enum Values {
    List(Vec<Value>),
    Spaced { a: f64, b: f64, n: usize, log: bool },
}

/// `[a, b, n]` (n an integer >= 1) or `[a, b]`: the items of a list, in one pass.
fn bounds<'de, A: SeqAccess<'de>>(mut seq: A, with_count: bool) -> Result<(f64, f64, usize), A::Error> {
    let shape = if with_count { "[a, b, n] (n an integer >= 1)" } else { "[a, b]" };
    let wrong = || de::Error::custom(format!("must be {shape}"));
    let a: Finite = seq.next_element()?.ok_or_else(wrong)?;
    let b: Finite = seq.next_element()?.ok_or_else(wrong)?;
    let n = if with_count {
        match seq.next_element::<usize>()? {
            Some(n) if n >= 1 => n,
            _ => return Err(wrong()),
        }
    } else {
        0
    };
    if seq.next_element::<de::IgnoredAny>()?.is_some() {
        return Err(wrong());
    }
    Ok((a.0, b.0, n))
}

/// `[a, b]` (N = 2) or `[a, b, n]` (N = 3, n an integer >= 1; 0 for N = 2).
pub(super) struct Bounds<const N: usize>(pub(super) f64, pub(super) f64, pub(super) usize);

impl<'de, const N: usize> Deserialize<'de> for Bounds<N> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct List<const N: usize>;
        impl<'de, const N: usize> Visitor<'de> for List<N> {
            type Value = Bounds<N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(if N == 3 { "[a, b, n]" } else { "[a, b]" })
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Bounds<N>, A::Error> {
                bounds(seq, N == 3).map(|(a, b, n)| Bounds(a, b, n))
            }
        }
        deserializer.deserialize_seq(List::<N>)
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SpacedTable {
    linspace: Option<Bounds<3>>,
    logspace: Option<Bounds<3>>,
}

const VALUES: &str = "a non-empty list, { linspace = [a, b, n] } or { logspace = [a, b, n] }";

impl<'de> Deserialize<'de> for Values {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Either;
        impl<'de> Visitor<'de> for Either {
            type Value = Values;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(VALUES)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Values, A::Error> {
                let mut items = Vec::new();
                while let Some(v) = seq.next_element()? {
                    items.push(v);
                }
                if items.is_empty() {
                    return Err(de::Error::custom(format!("an empty list is not allowed: must be {VALUES}")));
                }
                Ok(Values::List(items))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Values, A::Error> {
                let t = SpacedTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                match (t.linspace, t.logspace) {
                    (Some(Bounds(a, b, n)), None) => Ok(Values::Spaced { a, b, n, log: false }),
                    (None, Some(Bounds(a, b, n))) => Ok(Values::Spaced { a, b, n, log: true }),
                    _ => Err(de::Error::custom(format!("must be {VALUES}"))),
                }
            }
        }
        deserializer.deserialize_any(Either)
    }
}

/// A `[sample]` range: `[a, b]`, or `{ log = [a, b] }` (sampled uniformly in log).
pub(super) enum SampleRange {
    Linear(Bounds<2>),
    Log(Bounds<2>),
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct LogRange {
    log: Bounds<2>,
}

impl<'de> Deserialize<'de> for SampleRange {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Either;
        impl<'de> Visitor<'de> for Either {
            type Value = SampleRange;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("[a, b] or { log = [a, b] }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<SampleRange, A::Error> {
                bounds(seq, false).map(|(a, b, n)| SampleRange::Linear(Bounds(a, b, n)))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<SampleRange, A::Error> {
                LogRange::deserialize(de::value::MapAccessDeserializer::new(map)).map(|r| SampleRange::Log(r.log))
            }
        }
        deserializer.deserialize_any(Either)
    }
}

/// `[sample]`: the number of points, the seed, and the ranges of the sampled keys.
#[derive(Default)]
pub(super) struct Sample {
    pub(super) n: Option<usize>,
    pub(super) seed: u64,
    pub(super) ranges: Vec<(String, SampleRange)>,
}

impl<'de> Deserialize<'de> for Sample {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Table;
        impl<'de> Visitor<'de> for Table {
            type Value = Sample;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Sample, A::Error> {
                let mut sample = Sample::default();
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "n" => sample.n = Some(map.next_value()?),
                        "seed" => sample.seed = map.next_value()?,
                        _ => sample.ranges.push((key, map.next_value()?)),
                    }
                }
                Ok(sample)
            }
        }
        deserializer.deserialize_map(Table)
    }
}
