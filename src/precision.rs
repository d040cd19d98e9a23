//! Output resolution: numbers are written at the precision they carry, not as 17-digit
//! doubles. Each CSV column rounds to a fixed number of decimals ([`decimals`], named on the
//! row's field), JSON to [`JSON_DIGITS`] significant digits. A value rounded to `d` decimals
//! prints as that decimal, because the double nearest to k / 10^d has it as its shortest
//! representation. A leaf module: the row types of every layer use it.

/// `x` rounded to `d` decimals (NaN and infinities unchanged, -0 written as 0).
pub fn round_to(x: f64, d: i32) -> f64 {
    if !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(d);
    (x * scale).round() / scale + 0.0
}

/// `serialize_with` for a CSV column kept to `D` decimals.
pub fn decimals<const D: i32, S: serde::Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(round_to(*x, D))
}

/// Significant digits of the numbers in JSON summaries.
pub const JSON_DIGITS: usize = 6;

/// `x` to `digits` significant digits.
pub fn round_significant(x: f64, digits: usize) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x + 0.0;
    }
    format!("{x:.*e}", digits - 1)
        .parse()
        .expect("formatted float")
}
