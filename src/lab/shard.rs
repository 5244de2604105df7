//! A shard of a lab run (DESIGN §11): `--shard I/N` runs the measurements whose stable hash
//! of (scene, filter, spec, frame) falls in slice `I` of `N`. The hash is of the measurement's
//! own key, not of its place in a list, so adding a method or a scene leaves every other
//! measurement in the shard it was in; every build and machine computes the same slices.
//!
//! The hash is 64-bit FNV-1a over the key's fields, each followed by a 0x1f unit separator
//! (so `("ab", "c")` and `("a", "bc")` differ); a measurement belongs to shard
//! `hash mod N + 1`.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The key of one measurement: what a shard is chosen by and what a resumed run skips by.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct UnitKey {
    /// The scene's name (for the scaling study, its study, size and triangle count).
    pub scene: String,
    /// The filter's name.
    pub filter: String,
    /// The method's canonical spec.
    pub spec: String,
    /// The animation frame, for `animate`.
    pub frame: Option<usize>,
}

impl UnitKey {
    /// A key without a frame.
    pub fn new(scene: &str, filter: &str, spec: &str) -> Self {
        Self {
            scene: scene.to_string(),
            filter: filter.to_string(),
            spec: spec.to_string(),
            frame: None,
        }
    }

    /// The same key at animation frame `frame`.
    pub fn at_frame(mut self, frame: usize) -> Self {
        self.frame = Some(frame);
        self
    }

    /// The stable 64-bit hash of the key (see the module docs).
    pub fn stable_hash(&self) -> u64 {
        let frame = self.frame.map(|f| f.to_string()).unwrap_or_default();
        let mut h = Fnv1a::new();
        for field in [&self.scene, &self.filter, &self.spec, &frame] {
            h.write(field.as_bytes());
            h.write(&[0x1f]);
        }
        h.finish()
    }
}

impl fmt::Display for UnitKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {} {}", self.scene, self.filter, self.spec)?;
        if let Some(k) = self.frame {
            write!(f, " frame {k}")?;
        }
        Ok(())
    }
}

/// 64-bit FNV-1a: a byte-at-a-time hash whose value is fixed by its definition, unlike
/// `std`'s `DefaultHasher`, which may change between Rust releases.
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u64);

impl Fnv1a {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    pub fn new() -> Self {
        Self(Self::OFFSET)
    }

    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    pub fn finish(self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

/// Slice `index` (1-based) of `count`: `--shard I/N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// The whole run: shard 1 of 1.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`, or why not (`index` must be 1 to `count`).
    pub fn new(index: u32, count: u32) -> Result<Self, String> {
        if count == 0 || index == 0 || index > count {
            return Err(format!(
                "shard {index}/{count}: the index must be 1 to the count (e.g. 2/3)"
            ));
        }
        Ok(Self { index, count })
    }

    /// Whether the measurement `key` is in this shard.
    pub fn owns(self, key: &UnitKey) -> bool {
        self.of(key) == self
    }

    /// The shard of `count` that holds `key`.
    pub fn of(self, key: &UnitKey) -> Shard {
        Shard {
            index: (key.stable_hash() % u64::from(self.count)) as u32 + 1,
            count: self.count,
        }
    }

    /// Whether this is the whole run.
    pub fn is_whole(self) -> bool {
        self.count == 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("shard `{s}` is not I/N with 1 ≤ I ≤ N (e.g. 2/3)");
        let (i, n) = s.trim().split_once('/').ok_or_else(bad)?;
        let i: u32 = i.trim().parse().map_err(|_| bad())?;
        let n: u32 = n.trim().parse().map_err(|_| bad())?;
        Shard::new(i, n).map_err(|_| bad())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_its_published_test_vectors() {
        let hash = |s: &str| {
            let mut h = Fnv1a::new();
            h.write(s.as_bytes());
            h.finish()
        };
        assert_eq!(hash(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(hash("a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(hash("foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn shards_parse_and_refuse_nonsense() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
        assert_eq!(" 1 / 1 ".parse::<Shard>(), Ok(Shard::WHOLE));
        for bad in ["", "0/3", "4/3", "1/0", "3", "a/b", "-1/3", "1/3/4"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("I/N"), "{bad}: {e}");
        }
        assert_eq!(Shard { index: 2, count: 3 }.to_string(), "2/3");
    }

    #[test]
    fn every_key_is_in_exactly_one_shard_and_fields_do_not_run_together() {
        let keys: Vec<UnitKey> = (0..200)
            .map(|i| UnitKey::new(&format!("scene-{}", i % 7), "box", &format!("m/{i}")))
            .collect();
        for n in 1..6 {
            let mut counts = vec![0; n as usize];
            for k in &keys {
                let owners: Vec<u32> = (1..=n)
                    .filter(|&i| Shard::new(i, n).unwrap().owns(k))
                    .collect();
                assert_eq!(owners.len(), 1, "{k}");
                counts[owners[0] as usize - 1] += 1;
            }
            // 200 keys over n shards: none empty, none with more than twice its share.
            for c in counts {
                assert!(c > 0 && c <= 2 * 200 / n as usize, "{n}: {c}");
            }
        }
        let a = UnitKey::new("ab", "c", "d");
        let b = UnitKey::new("a", "bc", "d");
        assert_ne!(a.stable_hash(), b.stable_hash());
        assert_ne!(a.stable_hash(), a.clone().at_frame(0).stable_hash());
        assert_ne!(
            a.clone().at_frame(1).stable_hash(),
            a.clone().at_frame(10).stable_hash()
        );
    }
}
