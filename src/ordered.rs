//! Floats as unsigned integers whose order is the float's total order ([`f32::total_cmp`],
//! [`f64::total_cmp`]): depth keys that sort and compare as one integer.

/// `v`'s bits mapped so that unsigned order is [`f32::total_cmp`]'s.
#[inline]
pub fn ordered_bits(v: f32) -> u32 {
    let b = v.to_bits();
    if b >> 31 == 1 { !b } else { b | 0x8000_0000 }
}

/// `v`'s bits mapped so that unsigned order is [`f64::total_cmp`]'s.
#[inline]
pub fn ordered_bits_f64(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 { !b } else { b | 1 << 63 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_sort_as_total_cmp() {
        let mut rng = crate::rng::SplitMix64(11);
        let mut xs: Vec<f64> = (0..2000).map(|_| f64::from_bits(rng.next_u64())).collect();
        xs.extend([
            0.0,
            -0.0,
            1e-9,
            0.5,
            1.0,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ]);
        for a in &xs {
            for b in xs.iter().step_by(7) {
                assert_eq!(
                    ordered_bits_f64(*a).cmp(&ordered_bits_f64(*b)),
                    a.total_cmp(b)
                );
                let (a, b) = (*a as f32, *b as f32);
                assert_eq!(ordered_bits(a).cmp(&ordered_bits(b)), a.total_cmp(&b));
            }
        }
    }
}
