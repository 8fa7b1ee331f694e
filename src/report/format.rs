//! Numbers as the page writes them: values with their uncertainties the way
//! `sweep analyze` prints them, durations, counts of particle-steps.

/// Decimals for a value whose uncertainty (or, without one, magnitude) is
/// `scale`: three significant digits of it, as `sweep analyze` prints them.
fn decimals(scale: f64) -> usize {
    if !scale.is_finite() || scale == 0.0 {
        3
    } else {
        (2 - scale.abs().log10().floor() as i32).clamp(0, 8) as usize
    }
}

/// "v ± fit [bootstrap]" (1σ each), "v ± fit", or "v"; "–" for no value.
pub fn pm(v: f64, fit: f64, boot: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let scale = if fit.is_finite() && fit > 0.0 { fit } else { v };
    let d = decimals(scale);
    let mut s = format!("{v:.d$}");
    if fit.is_finite() {
        s.push_str(&format!(" ± {fit:.d$}"));
    }
    if boot.is_finite() {
        s.push_str(&format!(" [{boot:.d$}]"));
    }
    s
}

/// A plain number with about four significant digits.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-3) {
        return format!("{v:.3e}");
    }
    let d = (3 - v.abs().max(1e-300).log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.d$}")
}

/// Seconds as "1h02m", "3m05s" or "12.3 s".
pub fn duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "–".into();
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
    fn values_carry_the_digits_of_their_errors() {
        assert_eq!(pm(12.3456, 0.21, 0.35), "12.346 ± 0.210 [0.350]");
        assert_eq!(pm(12.3456, f64::NAN, f64::NAN), "12.3");
        assert_eq!(pm(f64::NAN, 1.0, 1.0), "–");
        assert_eq!(num(1234.5678), "1235");
        assert_eq!(num(2.5e7), "2.500e7");
        assert_eq!(duration(3725.0), "1h02m");
        assert_eq!(duration(12.34), "12.3 s");
    }
}
