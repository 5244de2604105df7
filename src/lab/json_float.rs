//! `f64` fields of the lab's JSON files that keep NaN and the infinities: a finite value is a
//! JSON number (shortest digits that read back bit for bit), the others are the strings
//! `"NaN"`, `"inf"` and `"-inf"` — JSON has no such numbers, and `serde_json` alone would
//! write `null` for all three. `null` reads back as NaN. Use with
//! `#[serde(with = "json_float")]`, or `json_float::option` for an `Option<f64>`.

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serializer};

/// Writes `v` as a number, or as `"NaN"`, `"inf"` or `"-inf"`.
pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else if v.is_nan() {
        s.serialize_str("NaN")
    } else if *v > 0.0 {
        s.serialize_str("inf")
    } else {
        s.serialize_str("-inf")
    }
}

/// Reads what [`serialize`] writes (and `null` as NaN).
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    d.deserialize_any(FloatVisitor)
}

struct FloatVisitor;

impl Visitor<'_> for FloatVisitor {
    type Value = f64;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number, \"NaN\", \"inf\", \"-inf\" or null")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
        match v {
            "NaN" => Ok(f64::NAN),
            "inf" => Ok(f64::INFINITY),
            "-inf" => Ok(f64::NEG_INFINITY),
            _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
        }
    }

    fn visit_unit<E: de::Error>(self) -> Result<f64, E> {
        Ok(f64::NAN)
    }
}

/// The same for an `Option<f64>` (`None` is `null`, so a NaN inside is written as `"NaN"`).
pub mod option {
    use super::*;

    /// Writes `None` as `null`, a value as [`super::serialize`] does.
    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => super::serialize(v, s),
            None => s.serialize_none(),
        }
    }

    /// Reads what [`serialize`] writes.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        #[derive(Deserialize)]
        struct Wrapped(#[serde(with = "super")] f64);
        Ok(Option::<Wrapped>::deserialize(d)?.map(|w| w.0))
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize, Debug)]
    struct Row {
        #[serde(with = "super")]
        x: f64,
        #[serde(with = "super::option", default)]
        y: Option<f64>,
    }

    fn round_trip(x: f64, y: Option<f64>) -> (f64, Option<f64>) {
        let text = serde_json::to_string(&Row { x, y }).unwrap();
        let back: Row = serde_json::from_str(&text).unwrap();
        (back.x, back.y)
    }

    #[test]
    fn every_value_reads_back_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1.2345678901234567e-7,
            0.1 + 0.2,
        ];
        let mut state = 0x1234_5678_9abc_def0u64;
        let randoms = (0..20_000).map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            f64::from_bits(state)
        });
        for x in specials.into_iter().chain(randoms) {
            if x.is_nan() {
                continue;
            }
            let (a, b) = round_trip(x, Some(x));
            assert_eq!(a.to_bits(), x.to_bits(), "{x:e}");
            assert_eq!(b.map(f64::to_bits), Some(x.to_bits()), "{x:e}");
        }
        let (a, b) = round_trip(f64::NAN, None);
        assert!(a.is_nan() && b.is_none());
        assert!(round_trip(1.0, Some(f64::NAN)).1.unwrap().is_nan());
        assert_eq!(
            serde_json::to_string(&Row {
                x: f64::NEG_INFINITY,
                y: Some(f64::NAN)
            })
            .unwrap(),
            r#"{"x":"-inf","y":"NaN"}"#
        );
        let old: Row = serde_json::from_str(r#"{"x":null}"#).unwrap();
        assert!(old.x.is_nan() && old.y.is_none());
        assert!(serde_json::from_str::<Row>(r#"{"x":"lots"}"#).is_err());
    }
}
