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

/// Appends `x` rounded to `d` decimals (d <= 6) to `out`, as the CSV writer prints the double
/// [`round_to`]`(x, d)` (ryu's shortest form: `0.0`, `12.0`, `-0.0125`, `3e-6`, `NaN`,
/// `inf`), with integer arithmetic and no allocation: the per-tick rows of a run cost a few
/// hundred instructions instead of a serde pass. Exact for |x| 10^d below 2^53.
pub fn write_fixed(out: &mut Vec<u8>, x: f64, d: u32) {
    debug_assert!(d <= 6);
    if !x.is_finite() {
        out.extend_from_slice(if x.is_nan() {
            b"NaN"
        } else if x > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    // A table, not powi: libm's pow was a third of the row's cost.
    const POW10: [f64; 7] = [1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6];
    let scaled = (x * POW10[d as usize]).round();
    if scaled.abs() >= 9.007_199_254_740_992e15 {
        // Beyond exact integers: the general path (never reached by a run's numbers).
        let mut b = ryu::Buffer::new();
        out.extend_from_slice(b.format(round_to(x, d as i32)).as_bytes());
        return;
    }
    let k = scaled as i64;
    if k == 0 {
        out.extend_from_slice(b"0.0");
        return;
    }
    if k < 0 {
        out.push(b'-');
    }
    // The digits of |k|, two at a time from a table.
    const PAIRS: &[u8; 200] = b"000102030405060708091011121314151617181920212223242526272829\
        303132333435363738394041424344454647484950515253545556575859\
        606162636465666768697071727374757677787980818283848586878889\
        90919293949596979899";
    let m = k.unsigned_abs();
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    let mut v = m;
    while v >= 100 {
        let r = 2 * (v % 100) as usize;
        v /= 100;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&PAIRS[r..r + 2]);
    }
    if v >= 10 {
        let r = 2 * v as usize;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&PAIRS[r..r + 2]);
    } else {
        i -= 1;
        buf[i] = b'0' + v as u8;
    }
    let digits = &buf[i..];
    let (n, d) = (digits.len(), d as usize);
    // ryu's shortest form of k / 10^d: the fraction without trailing zeros; below 1e-5 (only
    // a single digit at d = 6) in exponent form.
    let trim = |f: &[u8]| f.len() - f.iter().rev().take_while(|&&c| c == b'0').count();
    if n > d {
        let (int, frac) = digits.split_at(n - d);
        out.extend_from_slice(int);
        out.push(b'.');
        let keep = trim(frac);
        if keep == 0 {
            out.push(b'0');
        } else {
            out.extend_from_slice(&frac[..keep]);
        }
    } else if d == 6 && m < 10 {
        out.push(digits[0]);
        out.extend_from_slice(b"e-6");
    } else {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', d - n));
        out.extend_from_slice(&digits[..trim(digits)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSV writer's bytes for a rounded double: what `write_fixed` must reproduce.
    fn reference(x: f64, d: u32) -> String {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        w.serialize([round_to(x, d as i32)]).unwrap();
        let s = String::from_utf8(w.into_inner().unwrap()).unwrap();
        s.trim_end().to_string()
    }

    #[test]
    fn fixed_decimals_print_as_the_csv_writer_prints_the_rounded_double() {
        let mut rng = crate::rng::SplitMix::new(12345);
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            1e-7,
            3e-6,
            -4e-6,
            1e-5,
            0.000015,
            12.0,
            120.0,
            1e6,
            123456.789,
            -0.00005,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            4.9999995,
            0.0000005,
            -0.0000005,
            2.5e-6,
            1e12,
            9.99999e15,
        ];
        let mut out = Vec::new();
        for d in 0..=6 {
            let values = special.iter().copied().chain((0..20_000).map(|i| {
                let scale = 10f64.powi((i % 14) - 7);
                (rng.uniform() - 0.5) * 2.0 * scale
            }));
            for x in values {
                out.clear();
                write_fixed(&mut out, x, d);
                assert_eq!(
                    std::str::from_utf8(&out).unwrap(),
                    reference(x, d),
                    "x {x:e}, d {d}"
                );
            }
        }
    }
}
