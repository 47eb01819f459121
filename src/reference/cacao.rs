//! CACAO on the CPU, the twin of glsl/cacao_*.comp and glsl/common/cacao.glsl.
//! Images are row-major per layer; stored formats (R16F, UNORM8) are
//! rounded where the GPU stores them.

use super::normals::{decode_normal, reconstruct_normal, DepthView};
use super::ssao::{unorm8, NormalBuffer};
use crate::ao::{CacaoSettings, CacaoShape, Camera};
use glam::{Vec2, Vec3, Vec4};

/// f32 rounded through IEEE half (round to nearest even), as R16F stores it.
pub fn f16_round(v: f32) -> f32 {
    if v.is_nan() || v.is_infinite() {
        return v;
    }
    super::f16_to_f32(f32_to_f16(v))
}

/// IEEE half bits of an f32 (round to nearest even; overflow to infinity).
pub fn f32_to_f16(v: f32) -> u16 {
    let b = v.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    if v.is_nan() {
        return sign | 0x7e00;
    }
    let exp = ((b >> 23) & 0xff) as i32 - 127 + 15;
    let man = b & 0x7f_ffff;
    if exp <= 0 {
        if exp < -10 {
            return sign;
        }
        let m = (man | 0x80_0000) >> (1 - exp);
        let round = m & 0x1fff;
        let h = m >> 13;
        let h = if round > 0x1000 || (round == 0x1000 && (h & 1) == 1) {
            h + 1
        } else {
            h
        };
        return sign | h as u16;
    }
    if exp >= 31 {
        return sign | 0x7c00;
    }
    let h = ((exp as u32) << 10) | (man >> 13);
    let round = man & 0x1fff;
    let h = if round > 0x1000 || (round == 0x1000 && (h & 1) == 1) {
        h + 1
    } else {
        h
    };
    sign | h.min(0x7c00) as u16
}

/// A four-layer half-resolution image (and its MIPs for depth).
#[derive(Debug, Clone)]
pub struct Layers {
    /// Layer width (⌈w/2⌉).
    pub width: u32,
    /// Layer height (⌈h/2⌉).
    pub height: u32,
    /// `mips[m][layer][y * w_m + x]`.
    pub mips: Vec<[Vec<f32>; 4]>,
}

impl Layers {
    fn mip_size(&self, m: usize) -> (u32, u32) {
        ((self.width >> m).max(1), (self.height >> m).max(1))
    }
    /// Value at mip `m`, layer `l`, texel (x, y) clamped.
    pub fn at(&self, m: usize, l: usize, x: i32, y: i32) -> f32 {
        let (w, h) = self.mip_size(m);
        let x = x.clamp(0, w as i32 - 1) as u32;
        let y = y.clamp(0, h as i32 - 1) as u32;
        self.mips[m][l][(y * w + x) as usize]
    }
}

fn layer_offset(l: usize) -> (i32, i32) {
    ((l & 1) as i32, (l >> 1) as i32)
}

fn full_pixel(q: (i32, i32), l: usize, w: u32, h: u32) -> (i32, i32) {
    let (ox, oy) = layer_offset(l);
    (
        (q.0 * 2 + ox).min(w as i32 - 1),
        (q.1 * 2 + oy).min(h as i32 - 1),
    )
}

/// The layers a preset computes (`layer_step` 1 or 3).
pub fn computed_layers(layer_step: u32) -> Vec<usize> {
    (0..4).step_by(layer_step as usize).collect()
}

/// De-interleave of every `stride`-th pixel: view distance per layer, R16F,
/// mip 0 only; layers not computed stay NaN.
pub fn prepare(
    camera: &Camera,
    depth: &[f32],
    w: u32,
    h: u32,
    layer_step: u32,
    stride: u32,
) -> Layers {
    let (aw, ah) = (w.div_ceil(stride), h.div_ceil(stride));
    let (lw, lh) = (aw.div_ceil(2), ah.div_ceil(2));
    let view_z = super::PixelViewZ::new(camera, w, h);
    let mut mip0: [Vec<f32>; 4] = std::array::from_fn(|_| vec![f32::NAN; (lw * lh) as usize]);
    for l in computed_layers(layer_step) {
        for y in 0..lh as i32 {
            for x in 0..lw as i32 {
                let (ax, ay) = full_pixel((x, y), l, aw, ah);
                let (px, py) = (
                    (ax * stride as i32).min(w as i32 - 1),
                    (ay * stride as i32).min(h as i32 - 1),
                );
                let d = depth[(py as u32 * w + px as u32) as usize];
                let z = view_z.at(px as f32, py as f32, d);
                mip0[l][(y as u32 * lw + x as u32) as usize] = f16_round(z);
            }
        }
    }
    Layers {
        width: lw,
        height: lh,
        mips: vec![mip0],
    }
}

/// Re-interleave mip 0 without filtering (exact inverse of `prepare`).
pub fn interleave(layers: &Layers, w: u32, h: u32) -> Vec<f32> {
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let l = ((x & 1) + 2 * (y & 1)) as usize;
            out.push(layers.at(0, l, x >> 1, y >> 1));
        }
    }
    out
}

/// Adds MIP levels 1..mips: mean of the finite depths of each 2×2 block.
pub fn mips(layers: &mut Layers, mips: u32, layer_step: u32) {
    for m in 1..mips as usize {
        let (w, h) = layers.mip_size(m);
        let (pw, ph) = layers.mip_size(m - 1);
        let mut level: [Vec<f32>; 4] = std::array::from_fn(|_| vec![f32::NAN; (w * h) as usize]);
        for l in computed_layers(layer_step) {
            for y in 0..h {
                for x in 0..w {
                    let (mut sum, mut n) = (0.0f32, 0.0f32);
                    for i in 0..4u32 {
                        let sx = (x * 2 + (i & 1)).min(pw - 1);
                        let sy = (y * 2 + (i >> 1)).min(ph - 1);
                        let z = layers.mips[m - 1][l][(sy * pw + sx) as usize];
                        if !z.is_infinite() {
                            sum += z;
                            n += 1.0;
                        }
                    }
                    level[l][(y * w + x) as usize] =
                        f16_round(if n > 0.0 { sum / n } else { f32::INFINITY });
                }
            }
        }
        layers.mips.push(level);
    }
}

/// ASSAO's slope-tolerant depth edges (left, right, top, bottom).
pub fn edges(c: f32, l: f32, r: f32, t: f32, b: f32) -> Vec4 {
    let d = Vec4::new(l, r, t, b) - Vec4::splat(c);
    let slope = d + Vec4::new(d.y, d.x, d.w, d.z);
    let d = d.abs().min(slope.abs());
    (Vec4::splat(1.3) - d / (c * 0.040)).clamp(Vec4::ZERO, Vec4::ONE)
}

/// Two bits per direction in one UNORM8 value.
pub fn pack_edges(e: Vec4) -> f32 {
    let q = (e.clamp(Vec4::ZERO, Vec4::ONE) * 3.05).round();
    q.dot(Vec4::new(64.0, 16.0, 4.0, 1.0)) / 255.0
}

/// Inverse of `pack_edges`.
pub fn unpack_edges(packed: f32) -> Vec4 {
    let v = (packed * 255.0).round() as u32;
    Vec4::new(
        ((v >> 6) & 3) as f32,
        ((v >> 4) & 3) as f32,
        ((v >> 2) & 3) as f32,
        (v & 3) as f32,
    ) / 3.0
}

/// The 32 tap directions (see glsl/common/cacao.glsl).
#[allow(clippy::excessive_precision)]
pub const TAPS: [[f32; 2]; 32] = [
    [0.11941706, 0.03694003],
    [-0.19573396, 0.09253766],
    [0.10562896, -0.25878084],
    [0.11467307, 0.31020169],
    [-0.33347191, -0.17152691],
    [0.39993694, -0.10920367],
    [-0.24039913, 0.38122599],
    [-0.08620407, -0.47638625],
    [0.41024543, 0.31196744],
    [-0.54258412, 0.04977425],
    [0.38526764, -0.42390311],
    [0.00236316, 0.59947428],
    [-0.42399485, -0.45918772],
    [0.64725089, 0.05423362],
    [-0.53259018, 0.41167062],
    [0.11852298, -0.68580413],
    [0.38779387, 0.60435165],
    [-0.71490717, -0.18916327],
    [0.67338054, -0.35310572],
    [-0.26489185, 0.73430736],
    [-0.30830821, -0.73862781],
    [0.74377586, 0.34448871],
    [-0.79909545, 0.25410917],
    [0.42675851, -0.74313671],
    [0.19124685, 0.85384404],
    [-0.73228496, -0.51052300],
    [0.90200000, -0.12050312],
    [-0.59461941, 0.71119811],
    [-0.04270955, -0.94276237],
    [0.67994335, 0.67790268],
    [-0.97540932, -0.04125109],
    [0.75924997, -0.63868183],
];

/// The i-th tap, rotated by a quarter turn per layer.
pub fn tap(i: u32, layer: usize) -> Vec2 {
    let t = Vec2::from(TAPS[i as usize]);
    match layer & 3 {
        0 => t,
        1 => Vec2::new(-t.y, t.x),
        2 => -t,
        _ => Vec2::new(t.y, -t.x),
    }
}

/// Occlusion + packed edges per layer: `[layer][texel] = (occ, edges)`.
pub type LayerAo = [Vec<[f32; 2]>; 4];

/// The inputs every per-texel evaluation shares.
pub struct Context<'a> {
    /// Camera.
    pub camera: &'a Camera,
    /// Full-resolution hardware depth (for normals).
    pub depth: &'a [f32],
    /// Full-resolution size.
    pub size: (u32, u32),
    /// Engine normals, or rebuilt from depth.
    pub normals: Option<NormalBuffer<'a>>,
    /// Settings.
    pub settings: &'a CacaoSettings,
}

struct Texel {
    c: Vec3,
    n: Vec3,
    r_layer: f32,
    detail_sum: f32,
    dist: f32,
    packed_edges: f32,
}

impl Context<'_> {
    fn position_at(&self, full: Vec2, dist: f32) -> Vec3 {
        let (w, h) = self.size;
        let ndc = Vec2::new(
            full.x * (1.0 / w as f32) * 2.0 - 1.0,
            full.y * (1.0 / h as f32) * 2.0 - 1.0,
        );
        self.camera
            .view_from_ndc(ndc.x, ndc.y, self.camera.forward_sign() * dist)
    }

    fn obscurance(&self, c: Vec3, n: Vec3, s: Vec3) -> f32 {
        let (radius, h) = (self.settings.radius, self.settings.horizon_angle_threshold);
        let d = s - c;
        let len2 = d.dot(d);
        if len2 < 1e-12 {
            return 0.0;
        }
        (n.dot(d) / len2.sqrt() - h).max(0.0) * (1.0 - len2 / (radius * radius)).max(0.0)
    }

    fn stride(&self) -> i32 {
        self.settings.stride() as i32
    }

    /// AO-resolution pixel of a layer texel, and the full-resolution pixel it samples.
    fn pixels(&self, q: (i32, i32), l: usize) -> ((i32, i32), (i32, i32)) {
        let (w, h) = self.size;
        let s = self.stride();
        let (aw, ah) = (w.div_ceil(s as u32), h.div_ceil(s as u32));
        let pa = full_pixel(q, l, aw, ah);
        (
            pa,
            ((pa.0 * s).min(w as i32 - 1), (pa.1 * s).min(h as i32 - 1)),
        )
    }

    /// Full-resolution position of layer texel `tq`'s sample.
    fn sample_px(&self, tq: (i32, i32), l: usize) -> Vec2 {
        let (ox, oy) = layer_offset(l);
        let s = self.stride();
        Vec2::new(
            ((tq.0 * 2 + ox) * s) as f32 + 0.5,
            ((tq.1 * 2 + oy) * s) as f32 + 0.5,
        )
    }

    fn texel(&self, layers: &Layers, q: (i32, i32), l: usize) -> Option<Texel> {
        let dist = layers.at(0, l, q.0, q.1);
        if dist.is_infinite() {
            return None;
        }
        let (w, h) = self.size;
        let (_, p) = self.pixels(q, l);
        let c = self.position_at(Vec2::new(p.0 as f32 + 0.5, p.1 as f32 + 0.5), dist);
        let view = DepthView {
            camera: self.camera,
            depth: self.depth,
            width: w,
            height: h,
        };
        let n = match &self.normals {
            Some(nb) => {
                let n = decode_normal(
                    nb.encoding,
                    nb.texels[(p.1 as u32 * w + p.0 as u32) as usize],
                );
                nb.world_to_view.map(|m| (m * n).normalize()).unwrap_or(n)
            }
            None => reconstruct_normal(
                &view,
                self.settings.normal_quality,
                p.0,
                p.1,
                view.position_at(p.0, p.1),
            ),
        };
        let zs = [
            layers.at(0, l, q.0 - 1, q.1),
            layers.at(0, l, q.0 + 1, q.1),
            layers.at(0, l, q.0, q.1 - 1),
            layers.at(0, l, q.0, q.1 + 1),
        ];
        let e = edges(dist, zs[0], zs[1], zs[2], zs[3]);
        let wclip =
            self.camera.shader_coefficients()[2][2] * c.z + self.camera.shader_coefficients()[2][3];
        let r_layer = self.settings.radius * self.camera.shader_coefficients()[0][0].abs()
            / wclip.abs()
            * 0.5
            / (1.0 / w as f32)
            * 0.5
            / self.stride() as f32;
        let offs = [(-1, 0), (1, 0), (0, -1), (0, 1)];
        let mut detail_sum = 0.0;
        for (i, o) in offs.iter().enumerate() {
            if !zs[i].is_infinite() {
                let nq = (
                    (q.0 + o.0).clamp(0, layers.width as i32 - 1),
                    (q.1 + o.1).clamp(0, layers.height as i32 - 1),
                );
                detail_sum += self.obscurance(c, n, self.position_at(self.sample_px(nq, l), zs[i]));
            }
        }
        Some(Texel {
            c,
            n,
            r_layer,
            detail_sum,
            dist,
            packed_edges: pack_edges(e),
        })
    }

    /// The sums of `pairs` tap pairs over the disc of `disc_pairs` table taps.
    fn taps(
        &self,
        layers: &Layers,
        t: &Texel,
        q: (i32, i32),
        l: usize,
        pairs: u32,
        disc_pairs: u32,
    ) -> (f32, f32) {
        let mips = layers.mips.len();
        let r_taps = t.r_layer * (disc_pairs as f32 / pairs as f32).sqrt();
        let (mut sum, mut count) = (0.0, 0.0);
        for i in 0..pairs {
            let off = tap(i, l) * r_taps;
            let mip = if mips > 1 {
                (off.length().max(1.0).log2().floor() as i32 - 2).clamp(0, mips as i32 - 1) as usize
            } else {
                0
            };
            for side in [1.0f32, -1.0] {
                let pos = Vec2::new(q.0 as f32, q.1 as f32) + off * side;
                let tq = (
                    ((pos.x + 0.5).floor() as i32).clamp(0, layers.width as i32 - 1),
                    ((pos.y + 0.5).floor() as i32).clamp(0, layers.height as i32 - 1),
                );
                let (mw, mh) = layers.mip_size(mip);
                let mq = (
                    (tq.0 >> mip).min(mw as i32 - 1),
                    (tq.1 >> mip).min(mh as i32 - 1),
                );
                let z = layers.at(mip, l, mq.0, mq.1);
                count += 1.0;
                if z.is_infinite() {
                    continue;
                }
                sum += self.obscurance(t.c, t.n, self.position_at(self.sample_px(tq, l), z));
            }
        }
        (sum, count)
    }

    fn occlusion(&self, t: &Texel, sum: (f32, f32)) -> f32 {
        let s = self.settings;
        let fade = ((t.dist - s.fade_out_from) / (s.fade_out_to - s.fade_out_from).max(1e-6))
            .clamp(0.0, 1.0);
        let obs = (sum.0 + s.detail_shadow_strength * t.detail_sum)
            / (sum.1 + s.detail_shadow_strength * 4.0)
            * (1.0 - fade);
        (obs * s.shadow_strength())
            .clamp(0.0, 1.0)
            .powf(s.shadow_power)
            .min(s.shadow_clamp)
    }

    /// The base SSAO pass of `shape` (stored as RG8).
    pub fn ssao(&self, layers: &Layers, shape: CacaoShape) -> LayerAo {
        let mut out: LayerAo =
            std::array::from_fn(|_| vec![[f32::NAN; 2]; (layers.width * layers.height) as usize]);
        let pairs = shape.tap_pairs;
        for l in computed_layers(shape.layer_step) {
            for y in 0..layers.height as i32 {
                for x in 0..layers.width as i32 {
                    let v = match self.texel(layers, (x, y), l) {
                        None => [0.0, pack_edges(Vec4::ZERO)],
                        Some(t) => [
                            unorm8(self.occlusion(
                                &t,
                                self.taps(layers, &t, (x, y), l, pairs, shape.disc_pairs),
                            )),
                            t.packed_edges,
                        ],
                    };
                    out[l][(y as u32 * layers.width + x as u32) as usize] = v;
                }
            }
        }
        out
    }

    /// The adaptive pass: (refined AO, taps spent per texel).
    pub fn adaptive(
        &self,
        layers: &Layers,
        base: &LayerAo,
        importance: &Importance,
        shape: CacaoShape,
    ) -> (LayerAo, [Vec<u32>; 4]) {
        let base_pairs = shape.tap_pairs;
        let mut out: LayerAo =
            std::array::from_fn(|_| vec![[f32::NAN; 2]; (layers.width * layers.height) as usize]);
        let mut spent: [Vec<u32>; 4] =
            std::array::from_fn(|_| vec![0; (layers.width * layers.height) as usize]);
        let average =
            importance.load_sum as f32 / (255.0 * (importance.width * importance.height) as f32);
        let scale = (self.settings.adaptive_quality_limit / average.max(1e-4)).min(1.0);
        for l in computed_layers(shape.layer_step) {
            for y in 0..layers.height as i32 {
                for x in 0..layers.width as i32 {
                    let idx = (y as u32 * layers.width + x as u32) as usize;
                    let Some(t) = self.texel(layers, (x, y), l) else {
                        out[l][idx] = [0.0, pack_edges(Vec4::ZERO)];
                        continue;
                    };
                    let (p, _) = self.pixels((x, y), l);
                    let imp = importance.blurred
                        [((p.1 >> 3) as u32 * importance.width + (p.0 >> 3) as u32) as usize];
                    let effective = (imp * scale).clamp(0.0, 1.0);
                    let extra = (effective * (32 - base_pairs) as f32).round() as u32;
                    let all = base_pairs + extra;
                    let sum = self.taps(layers, &t, (x, y), l, all, shape.disc_pairs);
                    let mut occ = self.occlusion(&t, sum);
                    if extra > 0 {
                        let b = base[l][idx][0];
                        occ = b + (occ - b) * effective;
                    }
                    out[l][idx] = [unorm8(occ), t.packed_edges];
                    spent[l][idx] = base_pairs + extra;
                }
            }
        }
        (out, spent)
    }
}

mod output;
pub use output::*;
