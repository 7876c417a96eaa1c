//! The number parsers of flags and scene keys: finite values, f32 ranges, pairs and vectors.

/// A finite number.
pub fn parse_finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{s}' is not finite"))
    }
}

/// A number that rounds to a finite f32 (the shaders' precision), kept as given. The shortest
/// form of `f32::MAX`, 3.4028235e38, is such a number although it is above `f32::MAX as f64`.
pub fn parse_f32_range(s: &str) -> Result<f64, String> {
    let v = parse_finite(s)?;
    if (v as f32).is_finite() {
        Ok(v)
    } else {
        Err(format!("{} is beyond the largest 32-bit float ({:e})", crate::vocab::shortest(v), f32::MAX))
    }
}

/// [`parse_f32_range`] as the f32 it rounds to.
pub fn parse_f32_value(s: &str) -> Result<f32, String> {
    parse_f32_range(s).map(|v| v as f32)
}

/// A positive texel size, `X[,Y]`.
pub fn parse_texel_size(s: &str) -> Result<[f64; 2], String> {
    let [x, y] = parse_pair(s)?;
    if x > 0.0 && y > 0.0 {
        Ok([x, y])
    } else {
        Err(format!("texel size {s} must be positive"))
    }
}

fn parse_numbers<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(format!("expected {N} comma-separated numbers, got '{s}'"));
    }
    let mut out = [0.0f64; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = parse_finite(p)?;
    }
    Ok(out)
}

/// X,Y,Z.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    parse_numbers::<3>(s)
}

/// A,B, or one number for both.
pub fn parse_pair(s: &str) -> Result<[f64; 2], String> {
    if !s.contains(',') {
        return parse_numbers::<1>(s).map(|[v]| [v, v]);
    }
    parse_numbers::<2>(s)
}
