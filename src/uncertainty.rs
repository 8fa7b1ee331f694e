//! A value with its uncertainty as every output writes it ("v ± e [b]"):
//! `sweep analyze` and `sweep compare` on the terminal, `sweep report`'s page,
//! the figures' titles and legends. Depends on nothing else in the crate.
//!
//! One rule: the error is written to two significant digits (GUM, JCGM
//! 100:2008 §7.2.6: "at most two significant digits") and the value, and a
//! bootstrap error beside it, to the same decimal; a value without an error
//! gets three significant digits of its own (a whole number is not rounded
//! to tens: `12345 ± 678`). A number that would need more
//! than [`MAX_DECIMALS`] decimals, or whose magnitude reaches
//! [`SCIENTIFIC_FROM`], is written with one power of ten for all its parts:
//! `(1.235 ± 0.020)e-4`, typeset `(1.235 ± 0.020)·10⁻⁴`.
//!
//! Two characters depend on where the text goes ([`Medium`]): the terminal
//! gets ASCII (`-` for a negative sign and for no value), so that what it
//! prints can be pasted into a shell, a spreadsheet or Python; a typeset
//! page or figure gets the minus sign U+2212 (`−`, as the figures' tick
//! labels write it) and an en dash (`–`) for no value.

/// Significant digits of an error.
const ERROR_DIGITS: i32 = 2;
/// Significant digits of a value without an error.
const VALUE_DIGITS: i32 = 3;
/// The most decimals written before a number goes to a power of ten.
pub const MAX_DECIMALS: i32 = 6;
/// The magnitude from which a number goes to a power of ten.
pub const SCIENTIFIC_FROM: f64 = 1e6;

/// Where a text goes, which decides its minus sign and its "no value".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Medium {
    /// The terminal and plain text files: ASCII `-` for the sign and for no
    /// value; powers of ten as `e-4`.
    Plain,
    /// A page or a figure: `−` (U+2212) for the sign, `–` for no value,
    /// powers of ten as `·10⁻⁴`.
    Typeset,
}

impl Medium {
    /// What is written for a value that is missing (not finite).
    pub fn no_value(self) -> &'static str {
        match self {
            Medium::Plain => "-",
            Medium::Typeset => "–",
        }
    }

    /// `text` (a number as Rust formats it) with this medium's minus sign.
    pub fn minus(self, text: &str) -> String {
        match self {
            Medium::Plain => text.to_string(),
            Medium::Typeset => text.replace('-', "−"),
        }
    }
}

/// The digits 0 to 9 as superscripts.
const SUPERSCRIPTS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

/// An integer as superscript characters (`-4` → `⁻⁴`).
pub fn superscript(k: i32) -> String {
    let mut s = String::new();
    if k < 0 {
        s.push('⁻');
    }
    for c in k.unsigned_abs().to_string().chars() {
        s.push(SUPERSCRIPTS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// The decimal exponent of the last digit written of a number of magnitude
/// `scale` with `digits` significant digits (`0.0996` to two digits is
/// `0.10`, whose last digit is at −2, not −3). None for zero or not finite.
fn last_digit(scale: f64, digits: i32) -> Option<i32> {
    if !scale.is_finite() || scale == 0.0 {
        return None;
    }
    let first = scale.abs().log10().floor() as i32;
    let mut last = first - (digits - 1);
    // Rounding up to the next decade leaves one digit more than asked.
    if (scale.abs() / 10f64.powi(last)).round() >= 10f64.powi(digits) {
        last += 1;
    }
    Some(last)
}

/// The exponent of the last digit that `v` is written to when its
/// uncertainty is `scale` (two digits of it), or of its own three digits
/// when `scale` is not a positive number; None when `v` is zero with no scale.
fn last_digit_of(v: f64, scale: f64) -> Option<i32> {
    if scale.is_finite() && scale > 0.0 {
        last_digit(scale, ERROR_DIGITS)
    } else {
        last_digit(v, VALUE_DIGITS)
    }
}

/// `x` with `decimals` decimals, without a negative zero, in `medium`.
fn fixed(x: f64, decimals: usize, medium: Medium) -> String {
    let s = format!("{x:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return format!("{:.decimals$}", 0.0);
    }
    medium.minus(&s)
}

/// The power of ten that `v` and its uncertainty `scale` share when they
/// are written in scientific form, or None when they are written plainly.
fn shared_exponent(v: f64, scale: f64, last: i32) -> Option<i32> {
    let magnitude = v.abs().max(if scale.is_finite() { scale } else { 0.0 });
    if -last <= MAX_DECIMALS && magnitude < SCIENTIFIC_FROM {
        return None;
    }
    Some(magnitude.log10().floor() as i32)
}

/// `parts` (value first, then errors) written to the last digit `last`,
/// joined by `join`, with a shared power of ten where one is needed.
fn write_parts(
    parts: &[f64],
    last: i32,
    medium: Medium,
    join: impl Fn(&[String]) -> String,
) -> String {
    match shared_exponent(parts[0], parts.get(1).copied().unwrap_or(f64::NAN), last) {
        None => {
            let d = (-last).max(0) as usize;
            join(
                &parts
                    .iter()
                    .map(|&x| fixed(x, d, medium))
                    .collect::<Vec<_>>(),
            )
        }
        Some(k) => {
            let d = (k - last).max(0) as usize;
            let scale = 10f64.powi(k);
            let texts: Vec<String> = parts.iter().map(|&x| fixed(x / scale, d, medium)).collect();
            let body = join(&texts);
            let body = if parts.len() > 1 {
                format!("({body})")
            } else {
                body
            };
            match medium {
                Medium::Plain => format!("{body}e{k}"),
                Medium::Typeset => format!("{body}·10{}", superscript(k)),
            }
        }
    }
}

/// "v ± e [b]": the value `v` with its error `e` (1σ) and a second error `b`
/// (a bootstrap's, in brackets); an error that is not finite is left out,
/// and a value that is not finite is [`Medium::no_value`].
///
/// ```
/// use sweep::uncertainty::{pm, Medium};
/// assert_eq!(pm(12.3456, 0.21, 0.35, Medium::Plain), "12.35 ± 0.21 [0.35]");
/// assert_eq!(pm(-0.5, 0.0123, f64::NAN, Medium::Typeset), "−0.500 ± 0.012");
/// ```
pub fn pm(v: f64, e: f64, b: f64, medium: Medium) -> String {
    if !v.is_finite() {
        return medium.no_value().into();
    }
    let Some(last) = last_digit_of(v, e) else {
        return "0".into();
    };
    let mut parts = vec![v];
    let with_e = e.is_finite();
    if with_e {
        parts.push(e);
    }
    if b.is_finite() {
        parts.push(b);
    }
    let with_b = b.is_finite();
    write_parts(&parts, last, medium, |t: &[String]| {
        let mut s = t[0].clone();
        if with_e {
            s.push_str(&format!(" ± {}", t[1]));
        }
        if with_b {
            s.push_str(&format!(" [{}]", t[t.len() - 1]));
        }
        s
    })
}

/// The number `v` alone, to the digits that its uncertainty `scale` warrants
/// (the ends of a confidence interval, a tolerance): the digit of [`pm`]'s
/// value.
pub fn number(v: f64, scale: f64, medium: Medium) -> String {
    if !v.is_finite() {
        return medium.no_value().into();
    }
    match last_digit_of(v, scale) {
        None => "0".into(),
        Some(last) => write_parts(&[v], last, medium, |t: &[String]| t[0].clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Medium::{Plain, Typeset};

    #[test]
    fn values_take_two_digits_of_their_error() {
        let cases: &[(f64, f64, f64, Medium, &str)] = &[
            (12.3456, 0.21, 0.35, Plain, "12.35 ± 0.21 [0.35]"),
            (12.3456, 0.21, f64::NAN, Plain, "12.35 ± 0.21"),
            (1234.4, 56.0, f64::NAN, Plain, "1234 ± 56"),
            // A whole number is not rounded to tens.
            (12345.0, 678.0, f64::NAN, Plain, "12345 ± 678"),
            // 0.0996 rounds to 0.10: two digits, not 0.100.
            (0.51234, 0.0996, f64::NAN, Plain, "0.51 ± 0.10"),
            // Without an error: three digits of the value.
            (12.3456, f64::NAN, f64::NAN, Plain, "12.3"),
            (12.3456, 0.0, f64::NAN, Plain, "12.3 ± 0.0"),
            (0.0, f64::NAN, f64::NAN, Plain, "0"),
            (f64::NAN, 1.0, 1.0, Plain, "-"),
            (f64::NAN, 1.0, 1.0, Typeset, "–"),
            // The sign: ASCII on the terminal, U+2212 typeset; no "-0.0".
            (-2.3456, 0.12, f64::NAN, Plain, "-2.35 ± 0.12"),
            (-2.3456, 0.12, f64::NAN, Typeset, "−2.35 ± 0.12"),
            (-0.001, 0.12, f64::NAN, Plain, "0.00 ± 0.12"),
            // Tiny and huge numbers share one power of ten.
            (1.2346e-4, 2.0e-6, f64::NAN, Plain, "(1.235 ± 0.020)e-4"),
            (
                -1.2346e-4,
                2.0e-6,
                3.0e-6,
                Typeset,
                "(−1.235 ± 0.020 [0.030])·10⁻⁴",
            ),
            (6.761e8, 1.2e6, f64::NAN, Plain, "(6.761 ± 0.012)e8"),
            (6.761e8, f64::NAN, f64::NAN, Typeset, "6.76·10⁸"),
        ];
        for &(v, e, b, medium, expected) in cases {
            assert_eq!(
                pm(v, e, b, medium),
                expected,
                "pm({v}, {e}, {b}, {medium:?})"
            );
        }
    }

    #[test]
    fn a_number_alone_takes_the_digits_of_its_uncertainty() {
        assert_eq!(number(-1.23456, 0.05, Plain), "-1.235");
        assert_eq!(number(-1.23456, 0.05, Typeset), "−1.235");
        assert_eq!(number(5.0, 5.0, Plain), "5.0");
        assert_eq!(number(f64::INFINITY, 1.0, Plain), "-");
        assert_eq!(number(3.0e-9, f64::NAN, Plain), "3.00e-9");
    }

    #[test]
    fn superscripts() {
        assert_eq!(superscript(-12), "⁻¹²");
        assert_eq!(superscript(8), "⁸");
    }
}
