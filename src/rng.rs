//! SplitMix64 (Steele, Lea & Flood 2014): the one small deterministic generator of the crate —
//! jittered sample patterns, the reference's stratified samples, and the built-in scenes'
//! pseudo-random placements. A fixed seed gives the same stream on every machine.

/// A SplitMix64 stream; the field is its state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    #[inline]
    pub fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// A deterministic value in `[0, 1)` from `key`: the first output of the stream seeded
/// with `key`.
pub fn unit_hash(key: u64) -> f64 {
    SplitMix64(key).next_unit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // First outputs of splitmix64 seeded with 0 (the reference implementation's values).
        let mut r = SplitMix64(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        let u = unit_hash(42);
        assert!((0.0..1.0).contains(&u));
    }
}
