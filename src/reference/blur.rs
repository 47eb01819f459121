//! The blur passes on the CPU, twins of glsl/blur.comp, including bilinear
//! filtering with clamp-to-edge as the sampler does it.

use crate::ao::Blur;
use glam::Vec3;

/// A packed AO image (occlusion, normal · 0.5 + 0.5) as RGBA floats.
#[derive(Debug, Clone)]
pub struct Packed {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Row-major texels.
    pub texels: Vec<[f32; 4]>,
}

impl Packed {
    fn fetch(&self, x: i32, y: i32) -> [f32; 4] {
        let x = x.clamp(0, self.width as i32 - 1) as u32;
        let y = y.clamp(0, self.height as i32 - 1) as u32;
        self.texels[(y * self.width + x) as usize]
    }

    /// Bilinear sample at texel-space position (x, y) (texel centres at +0.5).
    fn bilinear(&self, x: f32, y: f32) -> [f32; 4] {
        let (fx, fy) = (x - 0.5, y - 0.5);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (ax, ay) = (fx - x0, fy - y0);
        let (x0, y0) = (x0 as i32, y0 as i32);
        let mut out = [0.0; 4];
        let taps = [
            (x0, y0, (1.0 - ax) * (1.0 - ay)),
            (x0 + 1, y0, ax * (1.0 - ay)),
            (x0, y0 + 1, (1.0 - ax) * ay),
            (x0 + 1, y0 + 1, ax * ay),
        ];
        for (tx, ty, w) in taps {
            let t = self.fetch(tx, ty);
            for c in 0..4 {
                out[c] += t[c] * w;
            }
        }
        out
    }
}

fn unpack_normal(t: [f32; 4]) -> Vec3 {
    Vec3::new(t[1], t[2], t[3]) * 2.0 - 1.0
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn normal_weight(n0: Vec3, t: [f32; 4]) -> f32 {
    smoothstep(0.8, 1.0, n0.dot(unpack_normal(t)))
}

/// One blur pass: returns (occlusion, centre normal) per pixel.
/// `kind` and `axis` mean what glsl/blur.comp's KIND and AXIS mean.
pub fn blur_pass(src: &Packed, kind: u32, axis: u32, iteration: u32) -> Vec<(f32, Vec3)> {
    let mut out = Vec::with_capacity(src.texels.len());
    let (ax, ay) = if axis == 0 { (1.0, 0.0) } else { (0.0, 1.0) };
    for y in 0..src.height as i32 {
        for x in 0..src.width as i32 {
            let t0 = src.fetch(x, y);
            let n0 = unpack_normal(t0);
            let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
            let occlusion = match kind {
                1 => {
                    let (offsets, weights) =
                        ([1.384_615_4, 3.230_769_2], [0.316_216_2, 0.070_270_27]);
                    let (mut sum, mut wsum) = (t0[0] * 0.227_027_03, 0.227_027_03);
                    for i in 0..2 {
                        let a = src.bilinear(cx - ax * offsets[i], cy - ay * offsets[i]);
                        let b = src.bilinear(cx + ax * offsets[i], cy + ay * offsets[i]);
                        let (wa, wb) = (
                            normal_weight(n0, a) * weights[i],
                            normal_weight(n0, b) * weights[i],
                        );
                        sum += a[0] * wa + b[0] * wb;
                        wsum += wa + wb;
                    }
                    sum / wsum
                }
                2 => {
                    let (mut sum, mut wsum) = (t0[0], 1.0);
                    for i in 0..4 {
                        let ox = if i & 1 == 0 { -1.0 } else { 1.0 };
                        let oy = if i & 2 == 0 { -1.0 } else { 1.0 };
                        let t = src.bilinear(cx + ox, cy + oy);
                        let w = normal_weight(n0, t);
                        sum += t[0] * w;
                        wsum += w;
                    }
                    sum / wsum
                }
                3 => {
                    let (offsets, weights) = ([1.285_714_3, 3.0], [21.0 / 64.0, 1.0 / 64.0]);
                    let mut o = t0[0] * (20.0 / 64.0);
                    for i in 0..2 {
                        o += weights[i]
                            * (src.bilinear(cx - ax * offsets[i], cy - ay * offsets[i])[0]
                                + src.bilinear(cx + ax * offsets[i], cy + ay * offsets[i])[0]);
                    }
                    o
                }
                4 => {
                    let o = iteration as f32 + 0.5;
                    0.25 * (src.bilinear(cx - o, cy - o)[0]
                        + src.bilinear(cx + o, cy - o)[0]
                        + src.bilinear(cx - o, cy + o)[0]
                        + src.bilinear(cx + o, cy + o)[0])
                }
                _ => t0[0],
            };
            out.push((occlusion, n0));
        }
    }
    out
}

fn repack(width: u32, height: u32, pass: Vec<(f32, Vec3)>) -> Packed {
    let texels = pass
        .into_iter()
        .map(|(o, n)| {
            [o, n.x * 0.5 + 0.5, n.y * 0.5 + 0.5, n.z * 0.5 + 0.5].map(super::ssao::unorm8)
        })
        .collect();
    Packed {
        width,
        height,
        texels,
    }
}

/// The whole blur chain of `blur` on an RGBA8-quantized packed image;
/// returns visibility (1 − occlusion) before the output format's rounding.
pub fn blur_chain(src: &Packed, blur: Blur) -> Vec<f32> {
    let (w, h) = (src.width, src.height);
    let last = match blur {
        Blur::None => blur_pass(src, 0, 0, 0),
        Blur::Bilateral => {
            let a = repack(w, h, blur_pass(src, 1, 0, 0));
            let b = repack(w, h, blur_pass(&a, 1, 1, 0));
            blur_pass(&b, 2, 0, 0)
        }
        Blur::Gaussian => {
            let a = repack(w, h, blur_pass(src, 3, 0, 0));
            blur_pass(&a, 3, 1, 0)
        }
        Blur::Kawase => blur_pass(src, 4, 0, 0),
    };
    last.into_iter().map(|(o, _)| 1.0 - o).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of flat, equally oriented texels with one fully occluded in
    /// the middle: a pass's response to it is its kernel.
    fn impulse(width: u32) -> Packed {
        let flat = [0.0, 0.5, 0.5, 1.0];
        let mut texels = vec![flat; width as usize];
        texels[(width / 2) as usize][0] = 1.0;
        Packed {
            width,
            height: 1,
            texels,
        }
    }

    fn response(kind: u32) -> Vec<f32> {
        let src = impulse(21);
        let out = blur_pass(&src, kind, 0, 0);
        (0..5).map(|d| out[10 + d].0).collect()
    }

    fn assert_kernel(kind: u32, kernel: &[f32]) {
        let got = response(kind);
        for (d, (g, k)) in got.iter().zip(kernel).enumerate() {
            assert!(
                (g - k).abs() < 1e-6,
                "kind {kind}: offset {d} gives {g}, the kernel {k} ({got:?})"
            );
        }
    }

    /// The bilateral blur's five bilinear taps are the 9-tap Gaussian of
    /// the 12th binomial row with its two outer pairs dropped (924 792 495
    /// 220 66 over 4070): swapping or changing a weight, in the shader and
    /// its twin alike, changes this response.
    #[test]
    fn the_bilateral_pass_is_the_nine_tap_gaussian() {
        let k = |c: f32| c / 4070.0;
        assert_kernel(1, &[k(924.0), k(792.0), k(495.0), k(220.0), k(66.0)]);
    }

    /// The Gaussian blur's three bilinear taps per side are the 7-tap
    /// binomial kernel 1 6 15 20 15 6 1 over 64.
    #[test]
    fn the_gaussian_pass_is_the_seven_tap_binomial() {
        assert_kernel(3, &[20.0 / 64.0, 15.0 / 64.0, 6.0 / 64.0, 1.0 / 64.0, 0.0]);
    }
}
