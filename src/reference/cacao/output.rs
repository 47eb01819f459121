//! CACAO's passes after the SSAO pass, on the CPU: the importance map, the
//! edge-aware blur, apply (re-interleave) and the half-resolution upsample.

use super::*;

/// The importance map and its blurs.
#[derive(Debug, Clone)]
pub struct Importance {
    /// Map width (⌈w/8⌉).
    pub width: u32,
    /// Map height (⌈h/8⌉).
    pub height: u32,
    /// max − min per block, as stored (UNORM8).
    pub raw: Vec<f32>,
    /// After blur A and B, as stored.
    pub blurred: Vec<f32>,
    /// The load counter: sum of the blurred map in 1/255 units.
    pub load_sum: u32,
}

/// Importance of every 8×8 block, then the two blurs and the load counter.
pub fn importance(ao: &LayerAo, lw: u32, lh: u32, w: u32, h: u32, layer_step: u32) -> Importance {
    let (iw, ih) = (w.div_ceil(8), h.div_ceil(8));
    let mut raw = Vec::with_capacity((iw * ih) as usize);
    for by in 0..ih {
        for bx in 0..iw {
            let (mut lo, mut hi) = (1.0f32, 0.0f32);
            for l in computed_layers(layer_step) {
                for i in 0..16u32 {
                    let qx = (bx * 4 + (i & 3)).min(lw - 1);
                    let qy = (by * 4 + (i >> 2)).min(lh - 1);
                    let v = ao[l][(qy * lw + qx) as usize][0];
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            raw.push(unorm8(hi - lo));
        }
    }
    let blur = |src: &[f32]| -> Vec<f32> {
        let mut out = Vec::with_capacity(src.len());
        for y in 0..ih as i32 {
            for x in 0..iw as i32 {
                let mut sum = 0.0;
                for i in 0..9 {
                    let sx = (x + i % 3 - 1).clamp(0, iw as i32 - 1) as u32;
                    let sy = (y + i / 3 - 1).clamp(0, ih as i32 - 1) as u32;
                    sum += src[(sy * iw + sx) as usize];
                }
                out.push(unorm8(
                    src[(y as u32 * iw + x as u32) as usize].max(sum / 9.0),
                ));
            }
        }
        out
    };
    let a = blur(&raw);
    let blurred = blur(&a);
    let load_sum = blurred.iter().map(|v| (v * 255.0).round() as u32).sum();
    Importance {
        width: iw,
        height: ih,
        raw,
        blurred,
        load_sum,
    }
}

/// One edge-aware 3×3 blur pass.
pub fn blur(src: &LayerAo, lw: u32, lh: u32, sharpness: f32, layer_step: u32) -> LayerAo {
    let mut out = src.clone();
    let at = |l: usize, x: i32, y: i32| {
        src[l][(y.clamp(0, lh as i32 - 1) as u32 * lw + x.clamp(0, lw as i32 - 1) as u32) as usize]
    };
    for l in computed_layers(layer_step) {
        for y in 0..lh as i32 {
            for x in 0..lw as i32 {
                let c = at(l, x, y);
                let e = (unpack_edges(c[1]) + Vec4::splat(1.0 - sharpness))
                    .clamp(Vec4::ZERO, Vec4::ONE);
                let offs = [(-1, 0), (1, 0), (0, -1), (0, 1)];
                let (mut sum, mut wsum) = (c[0], 1.0);
                for (i, o) in offs.iter().enumerate() {
                    sum += e[i] * at(l, x + o.0, y + o.1)[0];
                    wsum += e[i];
                }
                for i in 0..4usize {
                    let (ox, oy) = (
                        if i & 1 == 0 { -1 } else { 1 },
                        if i & 2 == 0 { -1 } else { 1 },
                    );
                    let w = e[if i & 1 == 0 { 0 } else { 1 }] * e[if i & 2 == 0 { 2 } else { 3 }];
                    sum += w * at(l, x + ox, y + oy)[0];
                    wsum += w;
                }
                out[l][(y as u32 * lw + x as u32) as usize] = [unorm8(sum / wsum), c[1]];
            }
        }
    }
    out
}

/// Apply: full-resolution visibility (before the output's rounding).
pub fn apply(ao: &LayerAo, lw: u32, w: u32, h: u32, layer_step: u32) -> Vec<f32> {
    let present = |l: usize| layer_step == 1 || l == 0 || l == 3;
    let texel = |x: i32, y: i32| {
        let l = ((x & 1) + 2 * (y & 1)) as usize;
        ao[l][((y >> 1) as u32 * lw + (x >> 1) as u32) as usize]
    };
    let offs = [(-1, 0), (1, 0), (0, -1), (0, 1)];
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let l = ((x & 1) + 2 * (y & 1)) as usize;
            let occ = if present(l) {
                let c = texel(x, y);
                let e = unpack_edges(c[1]);
                let (mut sum, mut wsum) = (c[0], 1.0);
                for (i, o) in offs.iter().enumerate() {
                    let n = (
                        (x + o.0).clamp(0, w as i32 - 1),
                        (y + o.1).clamp(0, h as i32 - 1),
                    );
                    let nl = ((n.0 & 1) + 2 * (n.1 & 1)) as usize;
                    if present(nl) && n != (x, y) {
                        sum += 0.5 * e[i] * texel(n.0, n.1)[0];
                        wsum += 0.5 * e[i];
                    }
                }
                sum / wsum
            } else {
                let (mut sum, mut wsum) = (0.0, 0.0);
                for (i, o) in offs.iter().enumerate() {
                    let n = (
                        (x + o.0).clamp(0, w as i32 - 1),
                        (y + o.1).clamp(0, h as i32 - 1),
                    );
                    let nl = ((n.0 & 1) + 2 * (n.1 & 1)) as usize;
                    if !present(nl) {
                        continue;
                    }
                    let t = texel(n.0, n.1);
                    let wgt = unpack_edges(t[1])[i ^ 1].max(0.01);
                    sum += wgt * t[0];
                    wsum += wgt;
                }
                if wsum > 0.0 {
                    sum / wsum
                } else {
                    0.0
                }
            };
            out.push(1.0 - occ);
        }
    }
    out
}

/// The half-resolution mode's bilateral 5×5 upsample: full-resolution
/// visibility from the half-resolution one (`half_vis`, as stored).
pub fn upsample(
    camera: &Camera,
    depth: &[f32],
    w: u32,
    h: u32,
    layers: &Layers,
    half_vis: &[f32],
) -> Vec<f32> {
    let (hw, hh) = (w.div_ceil(2), h.div_ceil(2));
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let d = depth[(y as u32 * w + x as u32) as usize];
            let sky = camera.is_sky(d);
            let z = if sky {
                f32::INFINITY
            } else {
                camera.forward_sign() * camera.view_z(d)
            };
            let hp = Vec2::new((x as f32 + 0.5) * 0.5 - 0.5, (y as f32 + 0.5) * 0.5 - 0.5);
            let base = ((hp.x + 0.5).floor() as i32, (hp.y + 0.5).floor() as i32);
            let (mut sum, mut wsum, mut nearest, mut best) = (0.0f32, 0.0f32, 1.0f32, 1e30f32);
            for j in -2..=2 {
                for i in -2..=2 {
                    let hx = (base.0 + i).clamp(0, hw as i32 - 1);
                    let hy = (base.1 + j).clamp(0, hh as i32 - 1);
                    let l = ((hx & 1) + 2 * (hy & 1)) as usize;
                    let hz = layers.at(0, l, hx >> 1, hy >> 1);
                    let v = half_vis[(hy as u32 * hw + hx as u32) as usize];
                    let dxy = Vec2::new(hx as f32, hy as f32) - hp;
                    let dz = if sky || hz.is_infinite() {
                        if sky == hz.is_infinite() {
                            0.0
                        } else {
                            1e30
                        }
                    } else {
                        (hz - z).abs() / z.max(1e-6)
                    };
                    if dz < best {
                        best = dz;
                        nearest = v;
                    }
                    let wgt = (-dxy.dot(dxy) / (2.0 * 1.5 * 1.5)).exp()
                        * (-(dz / 0.02) * (dz / 0.02)).exp();
                    sum += wgt * v;
                    wsum += wgt;
                }
            }
            out.push(if wsum > 1e-6 { sum / wsum } else { nearest });
        }
    }
    out
}
