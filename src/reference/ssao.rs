//! URP-style SSAO on the CPU, the twin of glsl/ssao.comp: same sample
//! pattern, same estimator, same falloff and contrast, in f32.

use super::normals::{decode_normal, reconstruct_normal, DepthView, NormalEncoding};
pub use crate::ao::NoiseTexture;
use crate::ao::{interleaved_gradient_noise, NoiseKind, SsaoSettings};
use glam::{Mat3, Vec2, Vec3};

const BETA: f32 = 0.002;
const EPSILON: f32 = 0.0001;
const R2_STEP: Vec2 = Vec2::new(0.754_877_7, 0.569_840_3);

/// An engine normal buffer as the shader reads it.
#[derive(Debug, Clone, Copy)]
pub struct NormalBuffer<'a> {
    /// Texels as floats (after the format's conversion).
    pub texels: &'a [[f32; 4]],
    /// How they encode normals.
    pub encoding: NormalEncoding,
    /// World-to-view rotation when the normals are in world space.
    pub world_to_view: Option<Mat3>,
}

/// Everything the SSAO pass reads.
#[derive(Debug, Clone, Copy)]
pub struct SsaoInputs<'a> {
    /// Depth and camera.
    pub view: DepthView<'a>,
    /// Engine normals, or `None` to rebuild them from depth.
    pub normals: Option<NormalBuffer<'a>>,
    /// The blue-noise texture.
    pub noise: &'a NoiseTexture,
    /// Pixel offset into the noise (the frame's rotation).
    pub noise_offset: (u32, u32),
}

/// The packed AO texels (occlusion, normal · 0.5 + 0.5) before 8-bit storage.
pub fn ssao(inputs: &SsaoInputs<'_>, settings: &SsaoSettings) -> Vec<[f32; 4]> {
    let v = &inputs.view;
    let camera = v.camera;
    let n_samples = settings.samples.max(1);
    let mut out = Vec::with_capacity((v.width * v.height) as usize);
    for y in 0..v.height as i32 {
        for x in 0..v.width as i32 {
            let c = v.position_at(x, y);
            let depth_o = camera.forward_sign() * c.z;
            if c.w == 0.0 || depth_o > settings.falloff_distance {
                out.push(pack(0.0, Vec3::ZERO));
                continue;
            }
            let idx = (y as u32 * v.width + x as u32) as usize;
            let n = match &inputs.normals {
                Some(nb) => {
                    let n = decode_normal(nb.encoding, nb.texels[idx]);
                    match nb.world_to_view {
                        Some(m) => (m * n).normalize(),
                        None => n,
                    }
                }
                None => reconstruct_normal(v, settings.normal_quality, x, y, c),
            };
            let noise = match settings.noise {
                NoiseKind::Blue => {
                    let s = inputs.noise.size;
                    let nx = (x as u32 + inputs.noise_offset.0) % s;
                    let ny = (y as u32 + inputs.noise_offset.1) % s;
                    Vec2::from(inputs.noise.rg[(ny * s + nx) as usize])
                }
                NoiseKind::InterleavedGradient => Vec2::new(
                    interleaved_gradient_noise(x as f32, y as f32),
                    interleaved_gradient_noise(x as f32 + 5.588238, y as f32 + 5.588238),
                ),
            };
            let mut ao = 0.0f32;
            for s in 0..n_samples {
                let r = (noise + (s + 1) as f32 * R2_STEP).fract();
                let u = r.x * 2.0 - 1.0;
                let theta = r.y * std::f32::consts::TAU;
                let ring = (1.0 - u * u).max(0.0).sqrt();
                let mut dir = Vec3::new(ring * theta.cos(), ring * theta.sin(), u);
                if dir.dot(n) < 0.0 {
                    dir = -dir;
                }
                dir *= ((s + 1) as f32 / n_samples as f32).sqrt() * settings.radius;
                let (sx, sy) = camera.project(c.truncate() + dir);
                let qx = ((sx * 0.5 + 0.5) * v.width as f32).floor();
                let qy = ((sy * 0.5 + 0.5) * v.height as f32).floor();
                if !(qx >= 0.0 && qy >= 0.0 && qx < v.width as f32 && qy < v.height as f32) {
                    continue;
                }
                let sp = v.position_at(qx as i32, qy as i32);
                if sp.w == 0.0 {
                    continue;
                }
                let inside = if (depth_o - camera.forward_sign() * sp.z).abs() < settings.radius {
                    1.0
                } else {
                    0.0
                };
                let d = (sp - c).truncate();
                ao += (d.dot(n) - BETA * depth_o).max(0.0) / (d.dot(d) + EPSILON) * inside;
            }
            ao *= settings.radius;
            let fade = 1.0 - depth_o / settings.falloff_distance;
            let ao = (ao * settings.intensity * fade * fade / n_samples as f32)
                .clamp(0.0, 1.0)
                .powf(settings.contrast);
            out.push(pack(ao, n));
        }
    }
    out
}

fn pack(occlusion: f32, n: Vec3) -> [f32; 4] {
    [occlusion, n.x * 0.5 + 0.5, n.y * 0.5 + 0.5, n.z * 0.5 + 0.5]
}

/// Rounds to what an 8-bit UNORM channel stores.
pub fn unorm8(v: f32) -> f32 {
    (v.clamp(0.0, 1.0) * 255.0).round() / 255.0
}

/// The packed texels as an RGBA8 image stores them.
pub fn quantize_rgba8(texels: &[[f32; 4]]) -> Vec<[f32; 4]> {
    texels.iter().map(|t| t.map(unorm8)).collect()
}
