//! GTAO on the CPU, the twin of glsl/gtao_prefilter.comp, glsl/gtao.comp and
//! glsl/gtao_denoise.comp.

use super::cacao::{edges, f16_round, pack_edges, unpack_edges};
use super::normals::{decode_normal, reconstruct_normal, DepthView};
use super::ssao::{unorm8, NoiseTexture, NormalBuffer};
use crate::ao::{interleaved_gradient_noise, Camera, GtaoSettings, NoiseKind};
use glam::{Vec2, Vec3, Vec4};
use std::f32::consts::{FRAC_PI_2, PI};

/// The view-distance pyramid: `levels[m]` is row-major at mip size.
#[derive(Debug, Clone)]
pub struct Pyramid {
    /// Level-0 width.
    pub width: u32,
    /// Level-0 height.
    pub height: u32,
    /// Levels, as R16F stores them.
    pub levels: Vec<Vec<f32>>,
}

impl Pyramid {
    fn size(&self, m: usize) -> (u32, u32) {
        ((self.width >> m).max(1), (self.height >> m).max(1))
    }
    /// Texel of level `m`, clamped.
    pub fn at(&self, m: usize, x: i32, y: i32) -> f32 {
        let (w, h) = self.size(m);
        self.levels[m]
            [(y.clamp(0, h as i32 - 1) as u32 * w + x.clamp(0, w as i32 - 1) as u32) as usize]
    }
}

/// The prefilter: linear view distance at level 0, then far-favouring 2×2 means.
pub fn prefilter(
    camera: &Camera,
    depth: &[f32],
    w: u32,
    h: u32,
    levels: u32,
    falloff: f32,
) -> Pyramid {
    let view_z = super::PixelViewZ::new(camera, w, h);
    let mut l0 = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let d = depth[(y * w + x) as usize];
            let z = view_z.at(x as f32, y as f32, d);
            l0.push(f16_round(z));
        }
    }
    let mut p = Pyramid {
        width: w,
        height: h,
        levels: vec![l0],
    };
    for m in 1..levels as usize {
        let (mw, mh) = p.size(m);
        let (pw, ph) = p.size(m - 1);
        let mut level = Vec::with_capacity((mw * mh) as usize);
        for y in 0..mh {
            for x in 0..mw {
                let z: Vec<f32> = (0..4u32)
                    .map(|i| {
                        p.levels[m - 1][((y * 2 + (i >> 1)).min(ph - 1) * pw
                            + (x * 2 + (i & 1)).min(pw - 1))
                            as usize]
                    })
                    .collect();
                let finite: Vec<f32> = z.iter().copied().filter(|v| !v.is_infinite()).collect();
                let v = if finite.is_empty() {
                    f32::INFINITY
                } else {
                    let far = finite.iter().copied().fold(0.0, f32::max);
                    let (mut sum, mut wsum) = (0.0, 0.0);
                    for v in &finite {
                        let wgt = (1.0 - (far - v) / falloff).clamp(0.0, 1.0);
                        sum += wgt * v;
                        wsum += wgt;
                    }
                    sum / wsum
                };
                level.push(f16_round(v));
            }
        }
        p.levels.push(level);
    }
    p
}

/// Inputs of the main pass.
pub struct GtaoInputs<'a> {
    /// Camera.
    pub camera: &'a Camera,
    /// Hardware depth (normals).
    pub depth: &'a [f32],
    /// The pyramid.
    pub pyramid: &'a Pyramid,
    /// Engine normals, or rebuilt.
    pub normals: Option<NormalBuffer<'a>>,
    /// Blue noise.
    pub noise: &'a NoiseTexture,
    /// Noise offset of the frame.
    pub noise_offset: (u32, u32),
}

/// The main pass: (visibility, packed edges) per pixel, as RG8 stores them.
pub fn gtao(inp: &GtaoInputs<'_>, s: &GtaoSettings) -> Vec<[f32; 2]> {
    let mut out = gtao_unstored(inp, s);
    for texel in &mut out {
        texel[0] = unorm8(texel[0]);
    }
    out
}

/// The main pass before its RG8 store: the halved visibility as the shader
/// holds it when it writes the bent-normal image's alpha.
pub fn gtao_unstored(inp: &GtaoInputs<'_>, s: &GtaoSettings) -> Vec<[f32; 2]> {
    let cam = inp.camera;
    let (w, h) = (inp.pyramid.width, inp.pyramid.height);
    let (slices, steps) = s.slices_steps();
    let [px, py, pzw] = cam.shader_coefficients();
    let view = DepthView {
        camera: cam,
        depth: inp.depth,
        width: w,
        height: h,
    };
    let inv = (1.0 / w as f32, 1.0 / h as f32);
    let position_at = |pc: Vec2, dist: f32| {
        cam.view_from_ndc(
            pc.x * inv.0 * 2.0 - 1.0,
            pc.y * inv.1 * 2.0 - 1.0,
            cam.forward_sign() * dist,
        )
    };
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let pyr = inp.pyramid;
            let dist = pyr.at(0, x, y);
            let zs = [
                pyr.at(0, x - 1, y),
                pyr.at(0, x + 1, y),
                pyr.at(0, x, y - 1),
                pyr.at(0, x, y + 1),
            ];
            if dist.is_infinite() {
                out.push([0.5, pack_edges(Vec4::ZERO)]); // visibility 1, halved
                continue;
            }
            let e = pack_edges(edges(dist, zs[0], zs[1], zs[2], zs[3]));
            let c = position_at(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), dist);
            let v = if cam.is_orthographic() {
                Vec3::new(0.0, 0.0, -cam.forward_sign())
            } else {
                -c.normalize()
            };
            let idx = (y as u32 * w + x as u32) as usize;
            let n = match &inp.normals {
                Some(nb) => {
                    let n = decode_normal(nb.encoding, nb.texels[idx]);
                    nb.world_to_view.map(|m| (m * n).normalize()).unwrap_or(n)
                }
                None => reconstruct_normal(&view, s.normal_quality, x, y, view.position_at(x, y)),
            };
            let radius = s.effective_radius();
            let falloff_range = s.falloff_range * radius;
            let falloff_mul = -1.0 / falloff_range;
            let falloff_add = (radius - falloff_range) / falloff_range + 1.0;
            let wclip = pzw[2] * c.z + pzw[3];
            let r_px = radius * px[0].abs() / wclip.abs() * 0.5 / inv.0;
            if r_px < 1.3 {
                out.push([0.5, e]); // visibility 1, halved
                continue;
            }
            let min_s = 1.3 / r_px;
            let noise = match s.noise {
                NoiseKind::Blue => {
                    let ns = inp.noise.size;
                    Vec2::from(
                        inp.noise.rg[(((y as u32 + inp.noise_offset.1) % ns) * ns
                            + (x as u32 + inp.noise_offset.0) % ns)
                            as usize],
                    )
                }
                NoiseKind::InterleavedGradient => Vec2::new(
                    interleaved_gradient_noise(x as f32, y as f32),
                    interleaved_gradient_noise(x as f32 + 5.588238, y as f32 + 5.588238),
                ),
            };
            let (mut vis, mut wsum) = (0.0f32, 0.0f32);
            let slice_x = (Vec3::X - v * v.x).normalize();
            let slice_y = v.cross(slice_x);
            for slice in 0..slices {
                let phi = (slice as f32 + noise.x) / slices as f32 * PI;
                // Uniform in angle around v, marched along that direction's
                // image on screen, as glsl/gtao.comp does.
                let slice_3d = slice_x * phi.cos() - slice_y * phi.sin();
                let towards = if cam.is_orthographic() {
                    slice_3d
                } else {
                    slice_3d - c * (slice_3d.z / c.z)
                };
                let omega =
                    Vec2::new(towards.x * px[0].signum(), towards.y * py[0].signum()).normalize();
                // Unit and perpendicular to v, so their cross is the unit
                // normal of the slice plane.
                let axis = slice_3d.cross(v);
                let proj_n = n - axis * n.dot(axis);
                let proj_len = proj_n.length();
                if proj_len < 1e-4 {
                    continue;
                }
                let sign_n = slice_3d.dot(proj_n).signum();
                let cos_n = (proj_n.dot(v) / proj_len).clamp(-1.0, 1.0);
                let n_angle = sign_n * cos_n.acos();
                // cos(n ± π/2) = ∓sin(n), as the shader computes them.
                let sin_n = n_angle.sin();
                let (low0, low1) = (-sin_n, sin_n);
                let (mut hc0, mut hc1) = (low0, low1);
                for step in 0..steps {
                    let t = (step as f32 + noise.y) / steps as f32;
                    let t = t.powf(s.sample_distribution_power) + min_s;
                    let offset = omega * (t * r_px);
                    let len_px = offset.length();
                    let mip = ((len_px.max(1.0).log2() - s.depth_mip_sampling_offset) as i32)
                        .clamp(0, pyr.levels.len() as i32 - 1)
                        as usize;
                    for side in 0..2 {
                        let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                        let sp = centre + if side == 0 { offset } else { -offset };
                        if sp.x < 0.0 || sp.y < 0.0 || sp.x >= w as f32 || sp.y >= h as f32 {
                            continue;
                        }
                        let Some((at, sz)) = tap_depth(pyr, mip, step == 0, sp, centre, omega)
                        else {
                            continue;
                        };
                        let delta = position_at(at, sz) - c;
                        let d_len = delta.length();
                        let fall_len = Vec3::new(
                            delta.x,
                            delta.y,
                            delta.z * (1.0 + s.thin_occluder_compensation),
                        )
                        .length();
                        let hor = (delta / d_len).dot(v);
                        let wgt = (fall_len * falloff_mul + falloff_add).clamp(0.0, 1.0);
                        if side == 0 {
                            hc0 = hc0.max(low0 + (hor - low0) * wgt);
                        } else {
                            hc1 = hc1.max(low1 + (hor - low1) * wgt);
                        }
                    }
                }
                let h0 = n_angle
                    + (-(hc1.clamp(-1.0, 1.0).acos()) - n_angle).clamp(-FRAC_PI_2, FRAC_PI_2);
                let h1 =
                    n_angle + (hc0.clamp(-1.0, 1.0).acos() - n_angle).clamp(-FRAC_PI_2, FRAC_PI_2);
                let arc0 = (cos_n + 2.0 * h0 * sin_n - (2.0 * h0 - n_angle).cos()) * 0.25;
                let arc1 = (cos_n + 2.0 * h1 * sin_n - (2.0 * h1 - n_angle).cos()) * 0.25;
                vis += proj_len * (arc0 + arc1);
                wsum += proj_len;
            }
            // The paper's estimator, stored halved and unclamped up to 2,
            // as glsl/gtao.comp does; `finish` clamps and raises it.
            let vis = if wsum > 0.0 { vis / slices as f32 } else { 1.0 };
            out.push([0.5 * vis.min(2.0), e]);
        }
    }
    out
}

/// Largest far / near ratio of the two depths around a tap that is still
/// interpolated (glsl/gtao.comp's GTAO_INTERPOLATION_SPREAD).
pub const INTERPOLATION_SPREAD: f32 = 1.25;

/// Where a tap at pixel-centre coordinates `sp` on the slice through
/// `centre` with screen direction `omega` lands, and its view distance,
/// as glsl/gtao.comp finds them. The nearest tap (`first_step`): at the
/// centre of the pixel column (row, for a mostly vertical slice) the point
/// is in, exactly on the slice, the depth interpolated between the two
/// pixels of that column around it, unless they straddle a depth edge;
/// there the nearer pixel's own point. Farther taps: the point itself with
/// the depth of the texel under it. `None` for the sky.
fn tap_depth(
    pyr: &Pyramid,
    mip: usize,
    first_step: bool,
    sp: Vec2,
    centre: Vec2,
    omega: Vec2,
) -> Option<(Vec2, f32)> {
    let (mw, mh) = pyr.size(mip);
    let texel = |x: i32, y: i32| {
        pyr.at(
            mip,
            (x >> mip).clamp(0, mw as i32 - 1),
            (y >> mip).clamp(0, mh as i32 - 1),
        )
    };
    if !first_step {
        let sz = texel(sp.x as i32, sp.y as i32);
        return (!sz.is_infinite()).then_some((sp, sz));
    }
    let x_major = omega.x.abs() >= omega.y.abs();
    let (u, cu, cw, slope) = if x_major {
        (sp.x, centre.x, centre.y, omega.y / omega.x)
    } else {
        (sp.y, centre.y, centre.x, omega.x / omega.y)
    };
    let major = u.floor() + 0.5;
    let minor = cw + (major - cu) * slope;
    let first = (minor - 0.5).floor();
    let t = minor - 0.5 - first;
    let (q0, q1) = if x_major {
        (
            (major as i32, first as i32),
            (major as i32, first as i32 + 1),
        )
    } else {
        (
            (first as i32, major as i32),
            (first as i32 + 1, major as i32),
        )
    };
    let (z0, z1) = (texel(q0.0, q0.1), texel(q1.0, q1.1));
    let (lo, hi) = (z0.min(z1), z0.max(z1));
    if hi.is_finite() && hi <= lo * INTERPOLATION_SPREAD {
        let at = if x_major {
            Vec2::new(major, minor)
        } else {
            Vec2::new(minor, major)
        };
        return Some((at, z0 + (z1 - z0) * t));
    }
    let (q, z) = if t < 0.5 { (q0, z0) } else { (q1, z1) };
    (!z.is_infinite()).then_some((Vec2::new(q.0 as f32 + 0.5, q.1 as f32 + 0.5), z))
}

/// The denoiser's last step on one denoised value (visibility halved, as
/// the passes store it): clamp, the final power, the 0.03 floor and, with
/// an albedo, the multi-bounce fit.
pub fn finish(v: f32, s: &GtaoSettings) -> f32 {
    let vis = (2.0 * v)
        .clamp(0.0, 1.0)
        .powf(s.final_value_power)
        .max(0.03);
    match s.multi_bounce_albedo {
        Some(rho) => {
            let (a, b, c) = (
                2.0404 * rho - 0.3324,
                -4.7951 * rho + 0.6417,
                2.7552 * rho + 0.6903,
            );
            vis.max(((vis * a + b) * vis + c) * vis)
        }
        None => vis,
    }
}

/// One denoise pass (values as stored in RG8; the last pass then `finish`es).
pub fn denoise(src: &[[f32; 2]], w: u32, h: u32, blur_beta: f32) -> Vec<[f32; 2]> {
    let at = |x: i32, y: i32| {
        src[(y.clamp(0, h as i32 - 1) as u32 * w + x.clamp(0, w as i32 - 1) as u32) as usize]
    };
    let mut out = Vec::with_capacity(src.len());
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let c = at(x, y);
            let e = unpack_edges(c[1]);
            let (mut sum, mut wsum) = (c[0] * blur_beta, blur_beta);
            for (i, o) in [(-1, 0), (1, 0), (0, -1), (0, 1)].iter().enumerate() {
                sum += e[i] * at(x + o.0, y + o.1)[0];
                wsum += e[i];
            }
            for i in 0..4usize {
                let (ox, oy) = (
                    if i & 1 == 0 { -1 } else { 1 },
                    if i & 2 == 0 { -1 } else { 1 },
                );
                let wgt =
                    0.5 * e[if i & 1 == 0 { 0 } else { 1 }] * e[if i & 2 == 0 { 2 } else { 3 }];
                sum += wgt * at(x + ox, y + oy)[0];
                wsum += wgt;
            }
            out.push([sum / wsum, c[1]]);
        }
    }
    out
}
