//! HBAO on the CPU, the twin of glsl/hbao.comp and glsl/hbao_blur.comp.

use super::normals::{decode_normal, reconstruct_normal, DepthView};
use super::ssao::{unorm8, NormalBuffer};
use crate::ao::{interleaved_gradient_noise, HbaoSettings};
use glam::{Vec2, Vec3};

/// Occlusion per pixel, as the R8 target stores it.
pub fn hbao(
    view: &DepthView<'_>,
    normals: Option<&NormalBuffer<'_>>,
    s: &HbaoSettings,
) -> Vec<f32> {
    let cam = view.camera;
    let [px, _, pzw] = cam.shader_coefficients();
    let (w, h) = (view.width, view.height);
    let sin_elevation = |v: Vec3| -cam.forward_sign() * v.z / v.length();
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let c = view.position_at(x, y);
            if c.w == 0.0 {
                out.push(0.0);
                continue;
            }
            let n = match normals {
                Some(nb) => {
                    let n =
                        decode_normal(nb.encoding, nb.texels[(y as u32 * w + x as u32) as usize]);
                    nb.world_to_view.map(|m| (m * n).normalize()).unwrap_or(n)
                }
                None => reconstruct_normal(view, s.normal_quality, x, y, c),
            };
            let c = c.truncate();
            let wclip = pzw[2] * c.z + pzw[3];
            let r_px = s.radius * px[0].abs() / wclip.abs() * 0.5 * w as f32;
            let step_px = (r_px / (s.steps + 1) as f32).max(1.0);
            if r_px < 1.0 {
                out.push(0.0);
                continue;
            }
            let noise = Vec2::new(
                interleaved_gradient_noise(x as f32, y as f32),
                interleaved_gradient_noise(x as f32 + 5.588238, y as f32 + 5.588238),
            );
            let mut ao = 0.0f32;
            for d in 0..s.directions {
                let angle = (d as f32 + noise.x) * std::f32::consts::TAU / s.directions as f32;
                let dir = Vec2::new(angle.cos(), angle.sin());
                let nq = (
                    (x as f32 + 0.5 + dir.x) * (1.0 / w as f32) * 2.0 - 1.0,
                    (y as f32 + 0.5 + dir.y) * (1.0 / h as f32) * 2.0 - 1.0,
                );
                let ra = cam.view_from_ndc(nq.0, nq.1, c.z);
                let rb = cam.view_from_ndc(nq.0, nq.1, 2.0 * c.z);
                let denom = n.dot(rb - ra);
                let t = if denom.abs() > 1e-9 {
                    ra + (rb - ra) * (n.dot(c - ra) / denom) - c
                } else {
                    Vec3::new(0.0, 0.0, -cam.forward_sign())
                };
                let tangent = sin_elevation(t).clamp(-1.0, 1.0).asin();
                let mut sin_prev = (tangent + s.angle_bias)
                    .min(std::f32::consts::FRAC_PI_2)
                    .sin();
                let mut dir_ao = 0.0;
                for step in 0..s.steps {
                    let off = dir * (step_px * (step as f32 + noise.y + 1.0));
                    let q = (
                        (x as f32 + off.x).round() as i32,
                        (y as f32 + off.y).round() as i32,
                    );
                    if q.0 < 0 || q.1 < 0 || q.0 >= w as i32 || q.1 >= h as i32 {
                        break;
                    }
                    let sp = view.position_at(q.0, q.1);
                    if sp.w == 0.0 {
                        continue;
                    }
                    let v = sp.truncate() - c;
                    let r2 = v.dot(v);
                    if r2 >= s.radius * s.radius {
                        continue;
                    }
                    let sin_h = sin_elevation(v);
                    if sin_h > sin_prev {
                        dir_ao += (1.0 - r2 / (s.radius * s.radius)) * (sin_h - sin_prev);
                        sin_prev = sin_h;
                    }
                }
                ao += dir_ao;
            }
            out.push(unorm8(
                (ao / s.directions as f32 * s.strength).clamp(0.0, 1.0),
            ));
        }
    }
    out
}

/// One cross-bilateral blur pass along `axis` (0: x) over occlusion.
pub fn blur(view: &DepthView<'_>, ao: &[f32], axis: u32, sharpness: f32) -> Vec<f32> {
    let cam = view.camera;
    let (w, h) = (view.width as i32, view.height as i32);
    let dist = |x: i32, y: i32| {
        let d = view.depth_at(x, y);
        if cam.is_sky(d) {
            f32::INFINITY
        } else {
            cam.forward_sign() * cam.view_z(d)
        }
    };
    let mut out = Vec::with_capacity(ao.len());
    for y in 0..h {
        for x in 0..w {
            let z0 = dist(x, y);
            let (mut sum, mut wsum) = (0.0f32, 0.0f32);
            for i in -4i32..=4 {
                let (qx, qy) = if axis == 0 {
                    ((x + i).clamp(0, w - 1), y)
                } else {
                    (x, (y + i).clamp(0, h - 1))
                };
                let z = dist(qx, qy);
                let dz = if z0.is_infinite() || z.is_infinite() {
                    if z0.is_infinite() == z.is_infinite() {
                        0.0
                    } else {
                        1e30
                    }
                } else {
                    (z - z0) * sharpness / z0
                };
                let wgt = (-((i * i) as f32) / 8.0 - dz * dz).exp();
                sum += wgt * ao[(qy * w + qx) as usize];
                wsum += wgt;
            }
            out.push(sum / wsum);
        }
    }
    out
}
