//! Numbers printed as C's `%g` (and C++ `std::cout` by default) prints them,
//! so our text output and `idiff`'s can be compared digit for digit.

/// `v` with `precision` significant digits in `%g` style: fixed notation
/// for exponents in [-4, precision), scientific otherwise, trailing zeros
/// removed; `nan`, `inf` and `-inf` as `idiff` prints them.
pub fn format_g(v: f64, precision: usize) -> String {
    if v.is_nan() {
        return "nan".to_string();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    if v == 0.0 {
        return if v.is_sign_negative() { "-0" } else { "0" }.to_string();
    }
    let p = precision.max(1);
    // The exponent after rounding to p digits decides the notation.
    let sci = format!("{:.*e}", p - 1, v);
    let (mantissa, exponent) = match sci.split_once('e') {
        Some((m, e)) => (m.to_string(), e.parse::<i32>().unwrap_or(0)),
        None => (sci.clone(), 0),
    };
    if exponent < -4 || exponent >= p as i32 {
        let sign = if exponent < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim_zeros(&mantissa), exponent.abs())
    } else {
        let decimals = (p as i32 - 1 - exponent).max(0) as usize;
        trim_zeros(&format!("{v:.decimals$}"))
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s.to_string() }
}

#[cfg(test)]
mod tests {
    use super::format_g;

    #[test]
    fn matches_printf_g() {
        // Expected strings are what `printf("%g")` prints for these values.
        let cases: [(f64, &str); 12] = [
            (0.0416666666, "0.0416667"),
            (0.102062072, "0.102062"),
            (19.8227123, "19.8227"),
            (0.25, "0.25"),
            (1e-6, "1e-06"),
            (0.00012345678, "0.000123457"),
            (0.000012345678, "1.23457e-05"),
            (123456.4, "123456"),
            (1234567.0, "1.23457e+06"),
            (999999.5, "1e+06"),
            (-2.5, "-2.5"),
            (100.0, "100"),
        ];
        for (v, want) in cases {
            assert_eq!(format_g(v, 6), want, "{v}");
        }
        assert_eq!(format_g(f64::INFINITY, 6), "inf");
        assert_eq!(format_g(f64::NAN, 6), "nan");
        assert_eq!(format_g(0.0, 6), "0");
        assert_eq!(format_g(0.5, 3), "0.5");
    }
}
