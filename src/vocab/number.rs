//! Numbers as people read them: the shortest text that reads back as the same value.

/// `v` in its shortest round-trip form: plain digits between 1e-5 and 1e16, else with an
/// exponent (`3.4028235e38`, not 39 digits).
pub fn shortest(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) || !a.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::shortest;

    #[test]
    fn numbers_print_in_their_shortest_form() {
        assert_eq!(shortest(f32::MAX as f64), "3.4028234663852886e38");
        assert_eq!(shortest(3.4028235e38), "3.4028235e38");
        assert_eq!(shortest(4.0), "4");
        assert_eq!(shortest(0.05), "0.05");
        assert_eq!(shortest(-1e-9), "-1e-9");
    }
}
