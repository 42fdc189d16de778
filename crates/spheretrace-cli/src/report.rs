//! Numbers for people: durations, rates and per-ray means.

use std::time::Duration;

/// `0.012 s`, `1.53 s`, `2 min 5.1 s`.
pub fn duration(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s < 60.0 {
        format!("{s:.3} s")
    } else {
        format!("{} min {:.1} s", (s / 60.0).floor(), s % 60.0)
    }
}

/// `count / d` with an SI prefix: `512`, `3.91 k`, `4.07 M`, `1.20 G`.
pub fn rate(count: u64, d: Duration) -> String {
    let secs = d.as_secs_f64();
    if secs <= 0.0 {
        return "n/a ".to_string();
    }
    let r = count as f64 / secs;
    let (v, prefix) = if r >= 1e9 {
        (r / 1e9, "G")
    } else if r >= 1e6 {
        (r / 1e6, "M")
    } else if r >= 1e3 {
        (r / 1e3, "k")
    } else {
        (r, "")
    };
    format!("{v:.2} {prefix}")
}

/// `total / count` with one decimal, or `n/a` for no rays.
pub fn mean(total: u64, count: u64) -> String {
    if count == 0 {
        "n/a".to_string()
    } else {
        format!("{:.1}", total as f64 / count as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats() {
        assert_eq!(duration(Duration::from_millis(12)), "0.012 s");
        assert_eq!(duration(Duration::from_secs(125)), "2 min 5.0 s");
        assert_eq!(rate(4_070_000, Duration::from_secs(1)), "4.07 M");
        assert_eq!(rate(512, Duration::from_secs(1)), "512.00 ");
        assert_eq!(rate(1, Duration::ZERO), "n/a ");
        assert_eq!(mean(10, 4), "2.5");
        assert_eq!(mean(10, 0), "n/a");
    }
}
