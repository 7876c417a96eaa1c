//! Edge rules: which texel stands in for an index outside `0..n` along one axis.

use std::fmt;
use std::str::FromStr;

/// How an axis continues past the image edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize)]
pub enum Wrap {
    /// Repeat the edge texel: `h[−1] = h[0]`, `h[n] = h[n−1]`.
    #[default]
    Clamp,
    /// Tile the image: `h[−1] = h[n−1]`, `h[n] = h[0]`.
    Repeat,
    /// Reflect about the edge texel: `h[−1] = h[1]`, `h[n] = h[n−2]`; for n = 1 it is `h[0]`.
    Mirror,
}

impl Wrap {
    /// Every wrap mode.
    pub const ALL: [Wrap; 3] = [Wrap::Clamp, Wrap::Repeat, Wrap::Mirror];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Clamp => "clamp",
            Wrap::Repeat => "repeat",
            Wrap::Mirror => "mirror",
        }
    }

    /// The in-range index that texel `i` of an axis of length `n` (n ≥ 1) reads.
    pub fn resolve(self, i: i64, n: usize) -> usize {
        debug_assert!(n > 0, "an axis has at least one texel");
        let n = n as i64;
        let j = match self {
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Mirror if n == 1 => 0,
            Wrap::Mirror => {
                // Reflection about the edge texels has period 2(n − 1).
                let period = 2 * (n - 1);
                let k = i.rem_euclid(period);
                if k < n {
                    k
                } else {
                    period - k
                }
            }
        };
        j as usize
    }
}

impl fmt::Display for Wrap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Wrap {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Wrap::ALL
            .into_iter()
            .find(|w| w.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown wrap mode '{s}' (expected clamp, repeat or mirror)"))
    }
}

#[cfg(test)]
mod tests {
    use super::Wrap;

    #[test]
    fn edge_rules_match_their_definitions() {
        assert_eq!(Wrap::Clamp.resolve(-1, 5), 0);
        assert_eq!(Wrap::Clamp.resolve(5, 5), 4);
        assert_eq!(Wrap::Repeat.resolve(-1, 5), 4);
        assert_eq!(Wrap::Repeat.resolve(5, 5), 0);
        assert_eq!(Wrap::Mirror.resolve(-1, 5), 1);
        assert_eq!(Wrap::Mirror.resolve(5, 5), 3);
        assert_eq!(Wrap::Mirror.resolve(-2, 5), 2);
        assert_eq!(Wrap::Mirror.resolve(-1, 1), 0);
        assert_eq!(Wrap::Mirror.resolve(1, 1), 0);
        assert_eq!(Wrap::Mirror.resolve(-1, 2), 1);
        assert_eq!(Wrap::Mirror.resolve(2, 2), 0);
        for w in Wrap::ALL {
            for i in 0..5 {
                assert_eq!(w.resolve(i, 5), i as usize, "{w} must not move in-range texels");
            }
        }
    }
}
