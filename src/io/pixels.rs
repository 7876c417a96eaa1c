//! How an image's samples become heights: the channel to read, sRGB decoding and inversion
//! ([`DecodeOptions`]), applied alike by the whole-image decoder and the streamed one.

use crate::vocab::SampleDepth;
use std::str::FromStr;

/// Which channel of a colour image holds the heights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum Channel {
    /// Gray images: the gray channel. Colour images: Rec. 709 luma
    /// 0.2126 R + 0.7152 G + 0.0722 B (after sRGB decoding with `--srgb`). EXR: Y, else R.
    #[default]
    Luma,
    /// Red (gray images: gray).
    R,
    /// Green (gray images: gray).
    G,
    /// Blue (gray images: gray).
    B,
    /// Alpha; an error where the image has none.
    A,
}

impl FromStr for Channel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "luma" | "y" => Ok(Channel::Luma),
            "r" | "red" => Ok(Channel::R),
            "g" | "green" => Ok(Channel::G),
            "b" | "blue" => Ok(Channel::B),
            "a" | "alpha" => Ok(Channel::A),
            _ => Err(format!("unknown channel '{s}' (expected r, g, b, a or luma)")),
        }
    }
}

/// How to turn an image's samples into heights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct DecodeOptions {
    /// The channel holding heights.
    pub channel: Channel,
    /// Use 1 − h (float input: −h).
    pub invert: bool,
    /// Decode the sRGB transfer function first (8/16-bit input only; alpha stays linear).
    pub srgb: bool,
}

/// How a pixel's normalized samples become one height: the channel pick, sRGB decoding and
/// inversion of [`DecodeOptions`]. Shared by the whole-image and the streamed decoders.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PixelRule {
    channels: usize,
    pick: Pick,
    srgb: bool,
    invert: bool,
    float: bool,
}

#[derive(Debug, Clone, Copy)]
enum Pick {
    One(usize),
    Luma,
}

impl PixelRule {
    pub(crate) fn new(channels: usize, depth: SampleDepth, options: &DecodeOptions) -> std::result::Result<Self, String> {
        let float = depth == SampleDepth::F32;
        if float && options.srgb {
            return Err("--srgb applies to 8- and 16-bit images; float samples are linear already".into());
        }
        let has_alpha = channels == 2 || channels == 4;
        let colour = channels >= 3;
        let pick = match (options.channel, colour) {
            (Channel::A, _) if !has_alpha => return Err("--channel a: the image has no alpha channel".into()),
            (Channel::A, _) => Pick::One(channels - 1),
            (_, false) => Pick::One(0),
            (Channel::Luma, true) => Pick::Luma,
            (Channel::R, true) => Pick::One(0),
            (Channel::G, true) => Pick::One(1),
            (Channel::B, true) => Pick::One(2),
        };
        let srgb = options.srgb && options.channel != Channel::A;
        Ok(Self { channels, pick, srgb, invert: options.invert, float })
    }

    /// Samples per pixel.
    pub(crate) fn channels(&self) -> usize {
        self.channels
    }

    /// For a rule that reads one sample of each pixel: which, and the height of every code of
    /// `bits` bits (`height` of the code over 2^bits − 1, so a lookup gives the same float).
    pub(crate) fn table(&self, bits: u32) -> Option<(usize, Vec<f32>)> {
        let Pick::One(i) = self.pick else { return None };
        let max = ((1u32 << bits) - 1) as f32;
        let mut pixel = [0f32; 4];
        let table = (0..=(1u32 << bits) - 1)
            .map(|code| {
                pixel[i] = code as f32 / max;
                self.height(&pixel[..self.channels])
            })
            .collect();
        Some((i, table))
    }

    /// The height of one pixel's samples (each normalized to [0, 1], or float as stored).
    #[inline]
    pub(crate) fn height(&self, pixel: &[f32]) -> f32 {
        let decode = |v: f32| if self.srgb { crate::math::mesh::carried::srgb_to_linear(v) } else { v };
        let v = match self.pick {
            Pick::One(i) => decode(pixel[i]),
            Pick::Luma => 0.2126 * decode(pixel[0]) + 0.7152 * decode(pixel[1]) + 0.0722 * decode(pixel[2]),
        };
        match (self.invert, self.float) {
            (false, _) => v,
            (true, false) => 1.0 - v,
            (true, true) => -v,
        }
    }
}

/// Which of an OpenEXR layer's channels holds the heights: Y, else R, for luma; otherwise the
/// named one. Names may carry a layer prefix ("height.Y"): the last component is matched.
pub(crate) fn exr_channel_index(names: &[String], channel: Channel) -> std::result::Result<usize, String> {
    let find = |want: &str| names.iter().position(|n| n.rsplit('.').next().is_some_and(|n| n.eq_ignore_ascii_case(want)));
    let (found, wanted) = match channel {
        Channel::Luma => (find("Y").or_else(|| find("R")), "Y or R"),
        Channel::R => (find("R"), "R"),
        Channel::G => (find("G"), "G"),
        Channel::B => (find("B"), "B"),
        Channel::A => (find("A"), "A"),
    };
    found.ok_or_else(|| format!("no channel {wanted}; the file has {}", if names.is_empty() { "none".into() } else { names.join(", ") }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lookup table gives, for every code, the float the rule computes from the sample
    /// (what the PNG row decoder relied on before it used tables).
    #[test]
    fn tables_hold_the_rules_own_heights_for_every_code() {
        let options = [
            DecodeOptions { channel: Channel::Luma, invert: false, srgb: false },
            DecodeOptions { channel: Channel::Luma, invert: true, srgb: false },
            DecodeOptions { channel: Channel::G, invert: false, srgb: true },
            DecodeOptions { channel: Channel::A, invert: true, srgb: true },
        ];
        for o in options {
            for (channels, depth, bits) in
                [(1, SampleDepth::U16, 16), (1, SampleDepth::U8, 8), (4, SampleDepth::U16, 16), (3, SampleDepth::U8, 8)]
            {
                let Ok(rule) = PixelRule::new(channels, depth, &o) else { continue };
                let Some((i, table)) = rule.table(bits) else {
                    assert!(matches!(rule.pick, Pick::Luma), "only luma of colour has no table");
                    continue;
                };
                let max = ((1u32 << bits) - 1) as f32;
                for code in 0..=(1u32 << bits) - 1 {
                    let mut pixel = [0.37f32; 4];
                    pixel[i] = code as f32 / max;
                    assert_eq!(
                        table[code as usize].to_bits(),
                        rule.height(&pixel[..channels]).to_bits(),
                        "{o:?} {channels} ch, code {code}"
                    );
                }
            }
        }
    }
}
