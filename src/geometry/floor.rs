//! Floors and ceilings to integers without a call to libm, which the baseline x86-64 target
//! (no SSE4.1 `roundsd`) makes for `f64::floor` and `f64::ceil`: pixel ranges are taken per
//! polygon, per row and per edge in the hot loops.

/// `x.floor() as i64` for every `x` (NaN and the infinities included).
#[inline]
pub fn floor_i64(x: f64) -> i64 {
    // Truncation is exact, and saturates as the cast of the floor does.
    let t = x as i64;
    if (t as f64) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `x.ceil() as i64` for every `x`, as [`floor_i64`].
#[inline]
pub fn ceil_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) < x {
        t.saturating_add(1)
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(x: f64) {
        assert_eq!(floor_i64(x), x.floor() as i64, "floor {x:e}");
        assert_eq!(ceil_i64(x), x.ceil() as i64, "ceil {x:e}");
    }

    #[test]
    fn equal_to_the_casts_of_libm() {
        let specials = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.5,
            -2.5,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            1e20,
            -1e20,
            4503599627370495.5,
            -4503599627370495.5,
            2f64.powi(63),
            -2f64.powi(63),
            2f64.powi(63) - 1024.0,
            9.3e18,
            -9.3e18,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut rng = crate::rng::SplitMix64(3);
        let randoms = (0..100_000).map(|_| f64::from_bits(rng.next_u64()));
        specials.into_iter().chain(randoms).for_each(check);
    }

    proptest::proptest! {
        #[test]
        fn equal_to_the_casts_of_libm_on_ranges(x in -1e7f64..1e7, k in 0i32..60) {
            check(x * 2f64.powi(k - 30));
        }
    }
}
