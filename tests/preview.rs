//! Lit previews: the GPU rendering against the CPU reference (math::shading), and what a
//! Lambert + Blinn–Phong preview must look like.

mod common;

use bumpbake::math::shading::{self, PreviewSettings, Space, View};
use bumpbake::{BakeSettings, HeightField, NormalMap, Outputs, SampleDepth, Scale, Surface};
use common::{assert_no_validation_messages, baker};

fn bumps(w: u32, h: u32) -> HeightField {
    HeightField::from_fn(w, h, SampleDepth::F32, |c, r| {
        let (x, y) = (c as f32 / w as f32, r as f32 / h as f32);
        0.5 + 0.2 * (12.0 * x).sin() * (9.0 * y).cos() + 0.1 * (31.0 * x + 17.0 * y).sin()
    })
}

fn largest_channel_difference(a: &[[u8; 4]], b: &[[u8; 4]]) -> u8 {
    a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0)
}

#[test]
fn gpu_previews_match_the_cpu_reference_within_one_code() {
    let Some(mut baker) = baker() else { return };
    let field = bumps(96, 48);
    let tangent = baker
        .bake(&field, &BakeSettings { scale: Scale::strength(6.0), ..Default::default() }, Outputs::NORMALS)
        .unwrap()
        .into_normals()
        .unwrap();
    let sphere_bake = BakeSettings { surface: Surface::Sphere { radius: 1.0 }, scale: Scale::strength(0.05), ..Default::default() };
    let object = baker.bake(&field, &sphere_bake, Outputs::NORMALS).unwrap().into_normals().unwrap();
    let cases: [(&NormalMap, PreviewSettings); 4] = [
        (&tangent, PreviewSettings::default()),
        (&tangent, PreviewSettings { view: View::Sphere, size: 200, ..Default::default() }),
        (&object, PreviewSettings { view: View::Sphere, space: Space::Object, size: 160, yaw_deg: 70.0, ..Default::default() }),
        (
            &tangent,
            PreviewSettings { light: [0.9, -0.2, 0.3], shininess: 8.0, specular: 0.8, albedo: [0.9, 0.5, 0.2], ..Default::default() },
        ),
    ];
    for (normals, s) in cases {
        let gpu = baker.preview(normals, &s).unwrap();
        let cpu = shading::render(&normals.texels, normals.width, normals.height, &s);
        assert_eq!((gpu.width, gpu.height), s.output_size(normals.width, normals.height));
        let d = largest_channel_difference(&gpu.pixels, &cpu);
        assert!(d <= 1, "{:?} {:?}: GPU and CPU differ by {d}/255", s.view, s.space);
    }
    assert_no_validation_messages(&baker);
}

#[test]
fn a_flat_map_lights_evenly_and_a_sphere_is_brightest_toward_the_light() {
    let Some(mut baker) = baker() else { return };
    let flat = NormalMap { width: 8, height: 8, texels: vec![[0.0, 0.0, 1.0]; 64] };
    let plane = baker.preview(&flat, &PreviewSettings::default()).unwrap();
    assert!(plane.pixels.iter().all(|p| *p == plane.pixels[0] && p[3] == 255));

    // Head-on light, no specular: on the sphere the centre is brightest, the rim darkest, and
    // the corners outside the disc transparent.
    let s = PreviewSettings { view: View::Sphere, size: 64, light: [0.0, 0.0, 1.0], specular: 0.0, ambient: 0.0, ..Default::default() };
    let sphere = baker.preview(&flat, &s).unwrap();
    let at = |i: usize, j: usize| sphere.pixels[j * 64 + i];
    assert_eq!(at(0, 0), [0, 0, 0, 0]);
    assert!(at(32, 32)[0] > at(60, 32)[0] && at(32, 32)[0] > at(32, 4)[0]);
    // Tilted light from the left: the left half outshines the right.
    let left = PreviewSettings { light: [-1.0, 0.0, 0.3], ..s };
    let lit = baker.preview(&flat, &left).unwrap();
    assert!(lit.pixels[32 * 64 + 12][0] > lit.pixels[32 * 64 + 52][0]);
    assert_no_validation_messages(&baker);
}
