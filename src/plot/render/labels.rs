//! Numbers as text: tick labels of linear and log axes, scientific notation
//! with superscript exponents (`6.76·10⁸`) for titles and legends.

use super::ticks::TICK_SLACK;
use crate::uncertainty::superscript;

/// A tick value this close to a whole decade (log10 units) is labelled as
/// the power of ten alone.
const DECADE_TOLERANCE: f64 = 1e-6;
/// Exponents (decimal) written out as plain decimals by [`sci`] rather than
/// as powers of ten.
const PLAIN_EXPONENTS: std::ops::RangeInclusive<i32> = -3..=3;

/// A value in scientific notation with `sig` significant digits, e.g. 6.76·10⁸.
pub(crate) fn sci(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if PLAIN_EXPONENTS.contains(&e) {
        return trim(&format!("{:.*}", (sig as i32 - 1 - e).max(0) as usize, v));
    }
    let mut m = v / 10f64.powi(e);
    let mut e = e;
    let digits = sig.saturating_sub(1);
    let mut ms = format!("{m:.digits$}");
    if ms.trim_start_matches('-').starts_with("10") {
        m /= 10.0;
        e += 1;
        ms = format!("{m:.digits$}");
    }
    let ms = trim(&ms);
    if ms == "1" {
        format!("10{}", superscript(e))
    } else if ms == "-1" {
        format!("−10{}", superscript(e))
    } else {
        format!("{ms}·10{}", superscript(e))
    }
}

/// A decimal without trailing zeros (nor a trailing point).
fn trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// The label of a log tick at `v` (log10): a power of ten, m·10ᵏ, or a plain
/// decimal when `plain`.
pub(super) fn log_label(v: f64, plain: bool) -> String {
    // Three significant digits, trailing zeros dropped (ticks are 1, 2, 5 ×
    // 10^k, or nice linear steps such as 15 or 2.5 on a short log axis).
    let sig3 = |x: f64| {
        let decimals = (2.0 - (x.log10() + TICK_SLACK).floor()).max(0.0) as usize;
        trim(&format!("{x:.decimals$}"))
    };
    if plain {
        return sig3(10f64.powf(v));
    }
    let k = v.round();
    if (v - k).abs() < DECADE_TOLERANCE {
        return format!("10{}", superscript(k as i32));
    }
    let e = (v + TICK_SLACK).floor();
    format!("{}·10{}", sig3(10f64.powf(v - e)), superscript(e as i32))
}

/// The label of a linear tick with `decimals` decimals (a true minus sign).
pub(super) fn linear_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // No "-0".
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return format!("{:.decimals$}", 0.0);
    }
    s.replace('-', "−")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::render::ticks::linear_ticks;

    #[test]
    fn labels() {
        assert_eq!(sci(6.761e8, 3), "6.76·10⁸");
        assert_eq!(sci(1e-9, 2), "10⁻⁹");
        assert_eq!(log_label(3.0, false), "10³");
        assert_eq!(log_label(2f64.log10() + 8.0, false), "2·10⁸");
        assert_eq!(log_label(-3.0, true), "0.001");
        assert_eq!(log_label(5f64.log10() - 2.0, true), "0.05");
        assert_eq!(log_label(2.0, true), "100");
        assert_eq!(linear_label(-0.0001, 2), "0.00");
        let (major, minor, d) = linear_ticks(0.5, 0.95);
        assert_eq!((major.len(), minor.len(), d), (5, 23, 1));
        assert_eq!(linear_label(major[4], d), "0.9");
        let (_, _, d) = linear_ticks(0.0, 17.0);
        assert_eq!(d, 1, "2.5 steps need a decimal");
    }
}
