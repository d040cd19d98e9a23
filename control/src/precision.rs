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

/// A table cell of `v` at [`JSON_DIGITS`] significant digits, empty where there is none (the
/// study's `results.csv`, compare's tables).
pub fn cell(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| {
        format!("{}", round_significant(x, JSON_DIGITS))
    })
}

/// A table cell of an input value `v` (a level a study ran, a bracket, a limit): the
/// shortest text that parses back to the same double, so that `--set KEY=TEXT` reruns the
/// very run the row reports (a study's outcome need not be monotone in the value, so its
/// last digits matter). Empty where there is none.
pub fn exact(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{:?}", x + 0.0))
}

/// `x` to `digits` significant digits.
pub fn round_significant(x: f64, digits: usize) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x + 0.0;
    }
    format!("{x:.*e}", digits - 1)
        .parse()
        .expect("formatted float")
}

/// Two-digit groups, "00" to "99", for writing integers two digits at a time.
const PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
    2021222324252627282930313233343536373839\
    4041424344454647484950515253545556575859\
    6061626364656667686970717273747576777879\
    8081828384858687888990919293949596979899";

/// `v`'s two digits (v < 100).
fn pair(v: u64) -> [u8; 2] {
    let i = 2 * v as usize;
    [PAIRS[i], PAIRS[i + 1]]
}

/// Writes the decimal digits of `v` at the start of `buf`; returns how many.
fn write_int(buf: &mut [u8], v: u64) -> usize {
    if v < 10 {
        buf[0] = b'0' + v as u8;
        return 1;
    }
    if v < 100 {
        buf[..2].copy_from_slice(&pair(v));
        return 2;
    }
    if v < 1_000 {
        buf[0] = b'0' + (v / 100) as u8;
        buf[1..3].copy_from_slice(&pair(v % 100));
        return 3;
    }
    if v < 10_000 {
        buf[..2].copy_from_slice(&pair(v / 100));
        buf[2..4].copy_from_slice(&pair(v % 100));
        return 4;
    }
    let mut tmp = [0u8; 20];
    let mut i = tmp.len();
    let mut v = v;
    while v >= 100 {
        i -= 2;
        tmp[i..i + 2].copy_from_slice(&pair(v % 100));
        v /= 100;
    }
    if v >= 10 {
        i -= 2;
        tmp[i..i + 2].copy_from_slice(&pair(v));
    } else {
        i -= 1;
        tmp[i] = b'0' + v as u8;
    }
    let n = tmp.len() - i;
    buf[..n].copy_from_slice(&tmp[i..]);
    n
}

/// Appends `x` rounded to `d` decimals (d <= 6) to `out`, as the CSV writer prints the double
/// [`round_to`]`(x, d)` (ryu's shortest form: `0.0`, `12.0`, `-0.0125`, `3e-6`, `NaN`,
/// `inf`), with integer arithmetic, few branches and no allocation: the per-tick rows of a
/// run cost about 15 ns a number instead of a serde pass. Exact for |x| 10^d below 2^53.
pub fn write_fixed(out: &mut Vec<u8>, x: f64, d: u32) {
    debug_assert!(d <= 6);
    // A table, not powi: libm's pow was a third of the row's cost.
    const POW10: [f64; 7] = [1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6];
    let y = x * POW10[d as usize];
    // NaN and the infinities take this branch too (`is_finite` fails them).
    if !y.is_finite() || y.abs() >= 9.007_199_254_740_992e15 {
        if x.is_nan() {
            out.extend_from_slice(b"NaN");
        } else if x.is_infinite() {
            out.extend_from_slice(if x > 0.0 { b"inf" } else { b"-inf" });
        } else {
            // Beyond exact integers: the general path (never reached by a run's numbers).
            let mut b = ryu::Buffer::new();
            out.extend_from_slice(b.format(round_to(x, d as i32)).as_bytes());
        }
        return;
    }
    // Rounded half away from zero as `f64::round`, without its libm call (baseline x86-64
    // has no rounding instruction): the cast truncates, and y - trunc(y) is exact.
    let t = y as i64;
    let f = y - t as f64;
    let k = t + (f >= 0.5) as i64 - (f <= -0.5) as i64;
    if k == 0 {
        out.extend_from_slice(b"0.0");
        return;
    }
    let m = k.unsigned_abs();
    if d == 6 && m < 10 {
        // Below 1e-5 (a single digit at d = 6) ryu writes the exponent form.
        if k < 0 {
            out.push(b'-');
        }
        out.extend_from_slice(&[b'0' + m as u8, b'e', b'-', b'6']);
        return;
    }
    // The integer part, and the fraction as six digits (d of them, then zeros); each
    // arm's division is by a constant.
    let (int, f6) = match d {
        0 => (m, 0),
        1 => (m / 10, m % 10 * 100_000),
        2 => (m / 100, m % 100 * 10_000),
        3 => (m / 1_000, m % 1_000 * 1_000),
        4 => (m / 10_000, m % 10_000 * 100),
        5 => (m / 100_000, m % 100_000 * 10),
        _ => (m / 1_000_000, m % 1_000_000),
    };
    // Sign, at most 16 integer digits, the point, eight bytes of fraction. Every copy below
    // is of a fixed size: copies of a varying length went through memcpy, whose size
    // branches mispredicted twice a number and cost more than the digits.
    let mut buf = [0u8; 32];
    buf[0] = b'-';
    let mut n = (k < 0) as usize;
    n += write_int(&mut buf[n..], int);
    buf[n] = b'.';
    let mut frac = [b'0'; 8];
    frac[0..2].copy_from_slice(&pair(f6 / 10_000));
    frac[2..4].copy_from_slice(&pair(f6 / 100 % 100));
    frac[4..6].copy_from_slice(&pair(f6 % 100));
    buf[n + 1..n + 9].copy_from_slice(&frac);
    // ryu's shortest form drops the fraction's trailing zeros (one kept if all are): the
    // '0' bytes at the end, counted without a loop.
    let zeros = u64::from_le_bytes(frac) ^ u64::from_le_bytes([b'0'; 8]);
    let len = (8 - zeros.leading_zeros() as usize / 8).max(1);
    let end = out.len() + n + 1 + len;
    out.extend_from_slice(&buf);
    out.truncate(end);
}

/// How a column of a per-tick file (`trace::RowFile`) prints its values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Format {
    /// Rounded to this many decimals (at most 6).
    Fixed(u32),
    /// One of these words (letters, digits, `_`, `-`); the value is the word's index.
    Word(&'static [&'static str]),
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
            // Halves and the double just below one half: round's ties go away from zero.
            2.5,
            -2.5,
            0.125,
            -0.125,
            0.499_999_999_999_999_94,
            1.000_000_5,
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
