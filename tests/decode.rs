//! Height decoding: sample scaling per depth, channel choice, invert and sRGB (no GPU needed).

mod common;

use bumpbake::io::{load_height, Channel, DecodeOptions};
use bumpbake::{Error, SampleDepth};
use common::write_png;
use png::{BitDepth, ColorType};

fn opts(channel: Channel, invert: bool, srgb: bool) -> DecodeOptions {
    DecodeOptions { channel, invert, srgb }
}

#[test]
fn eight_and_sixteen_bit_samples_scale_by_their_range() {
    let dir = tempfile::tempdir().unwrap();
    let p8 = dir.path().join("g8.png");
    write_png(&p8, 3, 1, ColorType::Grayscale, BitDepth::Eight, &[0, 51, 255]);
    let f = load_height(&p8, &DecodeOptions::default()).unwrap();
    assert_eq!(f.depth(), SampleDepth::U8);
    assert_eq!(f.texels(), &[0.0, 0.2, 1.0]);

    let p16 = dir.path().join("g16.png");
    let bytes: Vec<u8> = [0u16, 13107, 65535].iter().flat_map(|v| v.to_be_bytes()).collect();
    write_png(&p16, 3, 1, ColorType::Grayscale, BitDepth::Sixteen, &bytes);
    let f = load_height(&p16, &DecodeOptions::default()).unwrap();
    assert_eq!(f.depth(), SampleDepth::U16);
    assert_eq!(f.texels(), &[0.0, 0.2, 1.0]);
    let inv = load_height(&p16, &opts(Channel::Luma, true, false)).unwrap();
    assert_eq!(inv.texels(), &[1.0, 0.8, 0.0]);
}

#[test]
fn colour_images_give_luma_or_the_chosen_channel() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("rgba.png");
    write_png(&p, 1, 1, ColorType::Rgba, BitDepth::Eight, &[255, 0, 51, 102]);
    let h = |c| load_height(&p, &opts(c, false, false)).unwrap().texels()[0];
    assert!((h(Channel::Luma) - (0.2126 + 0.0722 * 0.2)).abs() < 1e-6);
    assert_eq!(h(Channel::R), 1.0);
    assert_eq!(h(Channel::G), 0.0);
    assert_eq!(h(Channel::B), 0.2);
    assert_eq!(h(Channel::A), 0.4);
    // sRGB decoding applies to colour channels, never to alpha.
    let srgb = |c| load_height(&p, &opts(c, false, true)).unwrap().texels()[0];
    assert!((srgb(Channel::B) - 0.033105).abs() < 1e-5, "{}", srgb(Channel::B));
    assert_eq!(srgb(Channel::A), 0.4);
}

#[test]
fn gray_images_have_no_alpha_to_choose() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.png");
    write_png(&p, 1, 1, ColorType::Grayscale, BitDepth::Eight, &[7]);
    let e = load_height(&p, &opts(Channel::A, false, false)).unwrap_err();
    assert!(e.to_string().contains("no alpha"), "{e}");
    assert_eq!(load_height(&p, &opts(Channel::G, false, false)).unwrap().texels()[0], 7.0 / 255.0);
}

#[test]
fn exr_heights_come_from_y_else_r_and_invert_to_minus_h() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let y = dir.path().join("y.exr");
    let ch =
        SpecificChannels::build().with_channel("Y").with_channel("Z").with_pixel_fn(|p: Vec2<usize>| (p.x() as f32 * 2.5 - 1.0, 9.0f32));
    Image::from_channels((3, 2), ch).write().to_file(&y).unwrap();
    let f = load_height(&y, &DecodeOptions::default()).unwrap();
    assert_eq!(f.depth(), SampleDepth::F32);
    assert_eq!((f.width(), f.height()), (3, 2));
    assert_eq!(f.texels(), &[-1.0, 1.5, 4.0, -1.0, 1.5, 4.0]);
    assert_eq!(load_height(&y, &opts(Channel::Luma, true, false)).unwrap().texels()[1], -1.5);

    let rgb = dir.path().join("rgb.exr");
    let ch = SpecificChannels::rgb(|p: Vec2<usize>| (p.x() as f32, 7.0f32, 8.0f32));
    Image::from_channels((2, 1), ch).write().to_file(&rgb).unwrap();
    assert_eq!(load_height(&rgb, &DecodeOptions::default()).unwrap().texels(), &[0.0, 1.0]);
    assert_eq!(load_height(&rgb, &opts(Channel::G, false, false)).unwrap().texels(), &[7.0, 7.0]);

    let e = load_height(&y, &opts(Channel::B, false, false)).unwrap_err();
    assert!(e.to_string().contains("no channel B") && e.to_string().contains("Y, Z"), "{e}");
    assert!(load_height(&y, &opts(Channel::Luma, false, true)).unwrap_err().to_string().contains("--srgb"));
}

#[test]
fn unreadable_inputs_are_decode_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    let text = dir.path().join("text.png");
    std::fs::write(&text, b"hello, world\n").unwrap();
    for (path, what) in [(&empty, "empty"), (&text, "not an image"), (&dir.path().to_path_buf(), "directory")] {
        let e = load_height(path, &DecodeOptions::default()).unwrap_err();
        assert!(matches!(e, Error::Decode { .. }), "{e:?}");
        assert_eq!(e.exit_code(), 1);
        let msg = e.to_string();
        assert!(msg.contains(&path.display().to_string()) && msg.contains(what), "{msg}");
    }
}
