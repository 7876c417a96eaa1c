//! Lit previews: a directional light with Lambert diffuse plus Blinn–Phong specular, seen
//! orthographically along −Z, on a flat plane or on a lat/long sphere. This is the CPU
//! reference the preview shader (`glsl/preview.comp`) is tested against.

use glam::DVec3;
use std::f64::consts::PI;

/// What the preview shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum View {
    /// The map on a plane facing the viewer, one pixel per texel.
    Plane,
    /// The map wrapped around a sphere (lat/long), seen from +Z.
    Sphere,
}

/// What the normal map's vectors are relative to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Space {
    /// Tangent space: on the sphere, carried by its frame (P̂_s, P̂_t, N̂).
    Tangent,
    /// Object space (a `--surface sphere` bake): used as they are.
    Object,
}

/// The light, the material and the view of a preview.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PreviewSettings {
    /// Plane or sphere.
    pub view: View,
    /// How to read the normals.
    pub space: Space,
    /// Side of the sphere view in pixels (the plane view is the map's size).
    pub size: u32,
    /// Direction toward the light (any length).
    pub light: [f64; 3],
    /// Light colour, linear.
    pub light_colour: [f64; 3],
    /// Diffuse albedo, linear.
    pub albedo: [f64; 3],
    /// Ambient light, as a fraction of the light colour.
    pub ambient: f64,
    /// Specular strength.
    pub specular: f64,
    /// Blinn–Phong exponent.
    pub shininess: f64,
    /// Sphere view: longitude at the centre of the disc, degrees.
    pub yaw_deg: f64,
}

impl Default for PreviewSettings {
    fn default() -> Self {
        Self {
            view: View::Plane,
            space: Space::Tangent,
            size: 512,
            light: [-0.4, 0.6, 0.7],
            light_colour: [1.0, 1.0, 1.0],
            albedo: [0.72, 0.72, 0.72],
            ambient: 0.08,
            specular: 0.35,
            shininess: 48.0,
            yaw_deg: 0.0,
        }
    }
}

impl PreviewSettings {
    /// The preview's size for a `w` × `h` map.
    pub fn output_size(&self, w: u32, h: u32) -> (u32, u32) {
        match self.view {
            View::Plane => (w, h),
            View::Sphere => (self.size, self.size),
        }
    }

    /// The unit light direction and Blinn's half vector (viewer along +Z).
    pub fn light_and_half(&self) -> (DVec3, DVec3) {
        let l = DVec3::from_array(self.light).normalize_or(DVec3::Z);
        (l, (l + DVec3::Z).normalize_or(DVec3::Z))
    }
}

/// The sRGB encoding of a linear value in [0, 1].
pub fn srgb_encode(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Lit colour (linear RGB) of a surface with unit normal `n`.
pub fn shade(s: &PreviewSettings, n: DVec3) -> DVec3 {
    let (l, h) = s.light_and_half();
    let light = DVec3::from_array(s.light_colour);
    let ndl = n.dot(l).max(0.0);
    let spec = if ndl > 0.0 { n.dot(h).max(0.0).powf(s.shininess) } else { 0.0 };
    DVec3::from_array(s.albedo) * light * (s.ambient + ndl) + light * (s.specular * spec)
}

/// Where pixel (i, j) of a `size`² sphere view looks: `None` off the disc, else the continuous
/// map position (column, row; integers at texel centres) on a `w` × `h` lat/long map, and the
/// sphere's unit frame (P̂_s, P̂_t, N̂) there in the view's coordinates.
pub fn sphere_pixel(s: &PreviewSettings, i: u32, j: u32, w: u32, h: u32) -> Option<((f64, f64), [DVec3; 3])> {
    let size = s.size as f64;
    let x = (i as f64 + 0.5) / size * 2.0 - 1.0;
    let y = 1.0 - (j as f64 + 0.5) / size * 2.0;
    let rr = x * x + y * y;
    if rr >= 1.0 {
        return None;
    }
    let z = (1.0 - rr).sqrt();
    let local_long = x.atan2(z);
    let lat = y.clamp(-1.0, 1.0).asin();
    let long = local_long + s.yaw_deg.to_radians();
    let c = (long + PI) / (2.0 * PI) * w as f64 - 0.5;
    let r = (PI / 2.0 - lat) / PI * h as f64 - 0.5;
    // The frame at the visible point (the view's own longitude, so it faces the viewer).
    let (sl, cl) = local_long.sin_cos();
    let (sp, cp) = lat.sin_cos();
    let t = DVec3::new(cl, 0.0, -sl);
    let b = DVec3::new(-sp * sl, cp, -sp * cl);
    let n = DVec3::new(cp * sl, sp, cp * cl);
    Some(((c, r), [t, b, n]))
}

/// The map's normal at continuous position (c, r), blended bilinearly from the four nearest
/// texels: longitude (columns) repeats, latitude (rows) clamps at the poles.
pub fn sample_bilinear(normals: &[[f32; 3]], w: u32, h: u32, c: f64, r: f64) -> DVec3 {
    let (c0, r0) = (c.floor(), r.floor());
    let (fx, fy) = (c - c0, r - r0);
    let at = |dc: f64, dr: f64| {
        let cc = (c0 + dc).rem_euclid(w as f64) as u32;
        let rr = (r0 + dr).clamp(0.0, h as f64 - 1.0) as u32;
        let n = normals[(rr * w + cc.min(w - 1)) as usize];
        DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64)
    };
    (1.0 - fx) * (1.0 - fy) * at(0.0, 0.0) + fx * (1.0 - fy) * at(1.0, 0.0) + (1.0 - fx) * fy * at(0.0, 1.0) + fx * fy * at(1.0, 1.0)
}

/// Renders the preview of a `w` × `h` normal map on the CPU: RGBA8, sRGB-encoded, row-major;
/// off the sphere's disc the pixels are transparent black.
pub fn render(normals: &[[f32; 3]], w: u32, h: u32, s: &PreviewSettings) -> Vec<[u8; 4]> {
    let (ow, oh) = s.output_size(w, h);
    let mut out = Vec::with_capacity(ow as usize * oh as usize);
    let encode = |c: DVec3| {
        let q = |v: f64| (srgb_encode(v) * 255.0).round() as u8;
        [q(c.x), q(c.y), q(c.z), 255]
    };
    let unit = |n: [f32; 3]| DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64).normalize_or(DVec3::Z);
    for j in 0..oh {
        for i in 0..ow {
            let px = match s.view {
                View::Plane => encode(shade(s, unit(normals[(j * w + i) as usize]))),
                View::Sphere => match sphere_pixel(s, i, j, w, h) {
                    None => [0, 0, 0, 0],
                    Some(((c, r), [t, b, n])) => {
                        let m = sample_bilinear(normals, w, h, c, r).normalize_or(DVec3::Z);
                        let world = match s.space {
                            Space::Object => rotate_yaw(m, -s.yaw_deg.to_radians()),
                            Space::Tangent => (t * m.x + b * m.y + n * m.z).normalize_or(n),
                        };
                        encode(shade(s, world))
                    }
                },
            };
            out.push(px);
        }
    }
    out
}

/// Rotates `v` about +Y by `angle` radians (turning object space into the view's space).
pub fn rotate_yaw(v: DVec3, angle: f64) -> DVec3 {
    let (s, c) = angle.sin_cos();
    DVec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
}
