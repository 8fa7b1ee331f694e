//! Numbers as the page writes them besides values with their uncertainties
//! (those are [`crate::uncertainty::pm`]'s, typeset): plain numbers (counts of
//! particle-steps, χ²), durations.

use crate::uncertainty::Medium::Typeset;

/// A plain number with about four significant digits, typeset (`−`).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return Typeset.no_value().into();
    }
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-3) {
        return Typeset.minus(&format!("{v:.3e}"));
    }
    let d = (3 - v.abs().max(1e-300).log10().floor() as i32).clamp(0, 6) as usize;
    Typeset.minus(&format!("{v:.d$}"))
}

/// Seconds as "1h02m", "3m05s" or "12.3 s".
pub fn duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return Typeset.no_value().into();
    }
    let s = seconds.round() as u64;
    if seconds >= 3600.0 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else if seconds >= 60.0 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{seconds:.1} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_durations() {
        assert_eq!(num(1234.5678), "1235");
        assert_eq!(num(-0.5), "−0.5000");
        assert_eq!(num(f64::NAN), "–");
        assert_eq!(num(2.5e7), "2.500e7");
        assert_eq!(duration(3725.0), "1h02m");
        assert_eq!(duration(12.34), "12.3 s");
    }
}
