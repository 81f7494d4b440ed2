//! Numbers as result files print them: 10 significant digits, shortest form.

/// Formats a number for a result file: rounded to 10 significant digits, then printed in the
/// shortest form that reads back as that rounded value (plain decimal for 1e-4 ≤ |v| < 1e15,
/// exponent form otherwise). The rounding removes the last-digit noise of unit conversion
/// (e.g. `1.0999999999999999` from mm → m → mm); 10 digits are far beyond the accuracy of
/// any result.
pub(crate) fn format_number(v: f64) -> String {
    let mut s = String::with_capacity(24);
    push_number(&mut s, v);
    s
}

/// [`format_number`] appended to `out`, without a temporary string. The 10 significant
/// digits come from [`ten_digits`] when it can tell them (an exact scaling by a power of ten,
/// nearly every value of a history), otherwise from the shortest digits of `v` (`{:e}`)
/// rounded to 10 significant digits as decimal text: the interval of reals that read back as
/// `v` is about 1e-16 of `v` wide, 10-digit rounding boundaries are 1e-9 of it apart, so the
/// shortest digits lie on the same side of the boundary as `v` itself, except when they are
/// the boundary (11 digits ending in 5), where `v` is rounded exactly (`{:.9e}`) instead. The
/// 10 digits are then laid out as the shortest form of the rounded value prints (the
/// shortest digits that read back as the double nearest a 10-digit decimal are that
/// decimal's own, trailing zeros dropped).
pub(crate) fn push_number(out: &mut String, v: f64) {
    use std::fmt::Write;
    if v == 0.0 || !v.is_finite() {
        // a zero of either sign is "0"; a value that is not finite never reaches a result
        // file (the tables refuse it), but is printed as Rust prints it
        if v == 0.0 {
            out.push('0');
        } else {
            let _ = write!(out, "{v}");
        }
        return;
    }
    let (mut digits, mut exp);
    if let Some((m, e)) = ten_digits(v.abs()) {
        // the integer's digits, most significant first
        digits = StackStr::<40>::new();
        let mut tmp = [0_u8; 20];
        let mut n = 0;
        let mut r = m;
        while r > 0 {
            tmp[n] = b'0' + (r % 10) as u8;
            r /= 10;
            n += 1;
        }
        for k in (0..n).rev() {
            digits.push_byte(tmp[k]);
        }
        exp = e;
    } else {
        let mut buf = StackStr::<40>::new();
        let _ = write!(buf, "{:e}", v.abs());
        (digits, exp) = digits_of(buf.as_bytes());
        if digits.len > 10 {
            let tail = &digits.bytes[10..digits.len];
            if tail == b"5" {
                // exactly between two 10-digit values in its shortest form: round exactly
                let mut exact = StackStr::<40>::new();
                let _ = write!(exact, "{:.9e}", v.abs());
                (digits, exp) = digits_of(exact.as_bytes());
            } else {
                let up = tail[0] >= b'5';
                digits.len = 10;
                if up {
                    let mut k = 10;
                    loop {
                        if k == 0 {
                            // 9.99...9 rounded up: 1 and one more in the exponent
                            digits.bytes[0] = b'1';
                            digits.len = 1;
                            exp += 1;
                            break;
                        }
                        k -= 1;
                        if digits.bytes[k] == b'9' {
                            digits.bytes[k] = b'0';
                        } else {
                            digits.bytes[k] += 1;
                            break;
                        }
                    }
                }
            }
        }
    }
    while digits.len > 1 && digits.bytes[digits.len - 1] == b'0' {
        digits.len -= 1;
    }
    layout(out, v < 0.0, &digits.bytes[..digits.len], exp);
}

/// Powers of ten that are exact doubles.
const EXACT_POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `a > 0` rounded to 10 significant digits as `(m, e)`, `m` the digits as an integer
/// (`1e9 <= m < 1e10`) and `e` the decimal exponent of the first (`a ~ m 10^(e - 9)`), when
/// that can be decided from one multiplication or division by an exact power of ten: the
/// scaled value then carries at most half an ulp of error (about 1e-6 at 1e10), so unless
/// its fraction lies within 1e-5 of one half, it rounds as the exact product does. `None`
/// near such a tie, near the ends of the digit range and for exponents beyond the exact
/// powers (|e - 9| > 22): the caller then rounds the shortest digits.
fn ten_digits(a: f64) -> Option<(u64, i32)> {
    // the decimal exponent from the binary one, corrected below where it is one off
    let e2 = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let mut e = (f64::from(e2) * std::f64::consts::LOG10_2).floor() as i32;
    for _ in 0..3 {
        let s = 9 - e;
        let m = if (0..=22).contains(&s) {
            a * EXACT_POWERS_OF_TEN[s as usize]
        } else if (-22..0).contains(&s) {
            a / EXACT_POWERS_OF_TEN[(-s) as usize]
        } else {
            return None;
        };
        if m < 1e9 {
            e -= 1;
            continue;
        }
        if m >= 1e10 {
            e += 1;
            continue;
        }
        if !(1e9 + 1.0..=1e10 - 1.0).contains(&m) {
            return None;
        }
        let fl = m.floor();
        let frac = m - fl;
        if (frac - 0.5).abs() < 1e-5 {
            return None;
        }
        let mut r = fl as u64 + u64::from(frac > 0.5);
        let mut e = e;
        if r == 10_000_000_000 {
            r = 1_000_000_000;
            e += 1;
        }
        return Some((r, e));
    }
    None
}

/// Writes the significant digits `d` (no trailing zero but for a single `0`) with decimal
/// exponent `exp` of the first: plain decimal for `-4 <= exp < 15`, `D.DDDeX` otherwise.
fn layout(out: &mut String, negative: bool, d: &[u8], exp: i32) {
    use std::fmt::Write;
    let push = |out: &mut String, b: &[u8]| out.push_str(std::str::from_utf8(b).unwrap_or(""));
    if negative {
        out.push('-');
    }
    if (-4..15).contains(&exp) {
        let n = d.len() as i32;
        if exp < 0 {
            out.push_str("0.");
            for _ in 0..(-exp - 1) {
                out.push('0');
            }
            push(out, d);
        } else if n > exp + 1 {
            let split = (exp + 1) as usize;
            push(out, &d[..split]);
            out.push('.');
            push(out, &d[split..]);
        } else {
            push(out, d);
            for _ in 0..(exp + 1 - n) {
                out.push('0');
            }
        }
    } else {
        push(out, &d[..1]);
        if d.len() > 1 {
            out.push('.');
            push(out, &d[1..]);
        }
        let _ = write!(out, "e{exp}");
    }
}

/// The significant digits and the decimal exponent of a number printed as `D.DDDDeX`.
fn digits_of(text: &[u8]) -> (StackStr<40>, i32) {
    let mut digits = StackStr::<40>::new();
    let mut exp = 0_i32;
    let mut k = 0;
    while k < text.len() {
        let c = text[k];
        if c == b'e' {
            let (neg, rest) = match text.get(k + 1) {
                Some(b'-') => (true, &text[k + 2..]),
                _ => (false, &text[k + 1..]),
            };
            for &e in rest {
                exp = exp * 10 + i32::from(e - b'0');
            }
            if neg {
                exp = -exp;
            }
            break;
        }
        if c.is_ascii_digit() {
            digits.push_byte(c);
        }
        k += 1;
    }
    (digits, exp)
}

/// A fixed-capacity ASCII string on the stack, for formatting a number without allocating.
struct StackStr<const N: usize> {
    bytes: [u8; N],
    len: usize,
}

impl<const N: usize> StackStr<N> {
    fn new() -> Self {
        StackStr {
            bytes: [0; N],
            len: 0,
        }
    }
    fn push_byte(&mut self, b: u8) {
        if self.len < N {
            self.bytes[self.len] = b;
            self.len += 1;
        }
    }
    fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

impl<const N: usize> std::fmt::Write for StackStr<N> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        if self.len + s.len() > N {
            return Err(std::fmt::Error);
        }
        self.bytes[self.len..self.len + s.len()].copy_from_slice(s.as_bytes());
        self.len += s.len();
        Ok(())
    }
}

/// The formatting [`format_number`] had before [`push_number`]: format, read back, format
/// again; kept for the test that the two agree.
#[cfg(test)]
fn format_number_reference(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let rounded: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    let a = rounded.abs();
    if (1e-4..1e15).contains(&a) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::{format_number, format_number_reference};

    #[test]
    fn numbers_round_trip_at_ten_digits() {
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(1.1 * 0.0254 / 0.0254), "1.1");
        assert_eq!(format_number(-2.5e-7), "-2.5e-7");
        assert_eq!(format_number(1.0e7), "10000000");
        assert_eq!(format_number(std::f64::consts::PI), "3.141592654");
        for v in [1.234_567_89e-12, 9.87e20, -0.5, 123_456.789] {
            let back: f64 = format_number(v).parse().unwrap();
            assert!(((back - v) / v).abs() < 1e-9, "{v}");
        }
    }

    /// The one-pass layout prints what formatting, reading back and formatting again printed,
    /// over values of every magnitude and sign, the range limits and roundings that carry
    /// into a new digit (9.9999999996 -> 10).
    #[test]
    fn one_pass_layout_equals_the_reference() {
        let mut values = vec![
            1e-4,
            9.9999999996e-5,
            1e15,
            9.99999999996e14,
            0.1,
            1.0,
            10.0,
            9.9999999996,
            123_456_789_012.0,
            1.5e-300,
            4.9e-324,
            1.5e308,
            -f64::MIN_POSITIVE,
            0.3048,
            25.4,
            1.0 / 3.0,
            -2.0 / 3.0,
            100.0,
            1e7,
            12_345.678_9,
        ];
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            // a xorshift walk over the bit patterns of finite doubles
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if v.is_finite() {
                values.push(v);
            }
            let e = ((x >> 11) % 40) as i32 - 20;
            values.push(((x % 2_000_001) as f64 - 1e6) * 10f64.powi(e));
        }
        // ties and near-ties at the 11th digit, which the fast path leaves to the exact one
        values.extend([
            1_234_567_890.5,
            12_345_678_905.0,
            9_999_999_999.5,
            999_999_999.95,
            0.123_456_789_05,
            1.000_000_000_5,
        ]);
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let k = 1_000_000_000 + x % 9_000_000_000;
            let e = ((x >> 40) % 30) as i32 - 15;
            values.push((k * 10 + 5) as f64 * 10f64.powi(e));
            values.push((k as f64 + 0.5 + 1e-6 * ((x >> 20) % 20) as f64) * 10f64.powi(e));
        }
        for v in values {
            assert_eq!(format_number(v), format_number_reference(v), "{v:e}");
            assert_eq!(format_number(-v), format_number_reference(-v), "{:e}", -v);
        }
        // where rounding to 10 digits passes the largest double, the old way read the rounded
        // text back as infinity and printed `inf`; the one-pass layout prints the digits
        assert_eq!(format_number_reference(f64::MAX), "inf");
        assert_eq!(format_number(f64::MAX), "1.797693135e308");
    }
}
