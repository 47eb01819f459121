//! CPU twin of the half-resolution evaluation's two passes
//! (glsl/half_depth.comp and glsl/upsample.comp).

use crate::ao::Camera;

/// The hardware depth at the top-left texel of every 2×2 block: a
/// `w.div_ceil(2)`×`h.div_ceil(2)` image.
pub fn half_depth(depth: &[f32], w: u32, h: u32) -> Vec<f32> {
    let (hw, hh) = (w.div_ceil(2), h.div_ceil(2));
    (0..hh)
        .flat_map(|y| (0..hw).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (qx, qy) = ((2 * x).min(w - 1), (2 * y).min(h - 1));
            depth[(qy * w + qx) as usize]
        })
        .collect()
}

/// Relative depth difference at which a texel's weight halves.
const DEPTH_SCALE: f32 = 0.02;
/// Below this much weight, the texel of nearest depth is taken.
const MIN_WEIGHT: f32 = 0.05;

/// The upsample of `half_vis` (visibility of the texels whose hardware
/// depth is `half_depth`) to `w`×`h`, guided by the full-resolution
/// hardware depth `depth`.
pub fn upsample(
    camera: &Camera,
    depth: &[f32],
    (w, h): (u32, u32),
    half_depth: &[f32],
    half_vis: &[f32],
) -> Vec<f32> {
    let (hw, hh) = (w.div_ceil(2) as i32, h.div_ceil(2) as i32);
    let at = |v: &[f32], x: i32, y: i32| v[(y.clamp(0, hh - 1) * hw + x.clamp(0, hw - 1)) as usize];
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let d = depth[(y * w + x) as usize];
            let sky = camera.is_sky(d);
            let z = camera.forward_sign() * camera.view_z(d);
            let (hx, hy) = ((x as f32 + 0.5) * 0.5 - 0.5, (y as f32 + 0.5) * 0.5 - 0.5);
            let (bx, by) = (hx.floor(), hy.floor());
            let (fx, fy) = (hx - bx, hy - by);
            let (bx, by) = (bx as i32, by as i32);
            // The shader's gather order: (i0, j1), (i1, j1), (i1, j0), (i0, j0).
            let corners = [(bx, by + 1), (bx + 1, by + 1), (bx + 1, by), (bx, by)];
            let bilinear = [
                (1.0 - fx) * fy,
                fx * fy,
                fx * (1.0 - fy),
                (1.0 - fx) * (1.0 - fy),
            ];
            let mut dz = [0.0f32; 4];
            let mut vis = [0.0f32; 4];
            for (i, &(cx, cy)) in corners.iter().enumerate() {
                let hd = at(half_depth, cx, cy);
                vis[i] = at(half_vis, cx, cy);
                let half_sky = camera.is_sky(hd);
                dz[i] = if sky || half_sky {
                    if sky == half_sky {
                        0.0
                    } else {
                        f32::INFINITY
                    }
                } else {
                    (camera.forward_sign() * camera.view_z(hd) - z).abs() / z.max(1e-6)
                };
            }
            let (mut sum, mut weight_sum) = (0.0f32, 0.0f32);
            for i in 0..4 {
                let r = dz[i] / DEPTH_SCALE;
                let wgt = bilinear[i] / (1.0 + r * r);
                sum += wgt * vis[i];
                weight_sum += wgt;
            }
            let mut nearest = 3;
            for i in 0..3 {
                if dz[i] < dz[nearest] {
                    nearest = i;
                }
            }
            out.push(if weight_sum > MIN_WEIGHT {
                sum / weight_sum
            } else {
                vis[nearest]
            });
        }
    }
    out
}
