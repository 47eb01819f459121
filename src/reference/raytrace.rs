//! Ground-truth ambient occlusion by ray tracing the scene's triangles on the
//! CPU, the definition the screen-space techniques approximate.
//!
//! **The AO computed here.** For the surface point p seen through a pixel
//! centre (the first hit of the primary ray of the same camera the G-buffer
//! uses) with geometric normal n (facing the camera),
//!
//! V(p) = 1 − E_ω[ hit(ω) · f(t(ω)) ],  ω ~ cosine-weighted hemisphere around n,
//!
//! where hit(ω) says whether the ray p + t·ω hits geometry at some t ≤ R,
//! t(ω) is the nearest hit distance, and f is the distance falloff
//! f(t) = 1 − (t / R)² (so an occluder touching p counts fully and one at the
//! radius not at all). With R = ∞ (no radius) f ≡ 1 and V is the plain
//! cosine-weighted visible fraction, which the analytic tests check. Sky
//! pixels (no primary hit) have no value.

use crate::ao::Camera;
use glam::{Mat4, Vec3};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A triangle soup with a bounding-volume hierarchy over it.
pub struct Bvh {
    tris: Vec<[Vec3; 3]>,
    nodes: Vec<Node>,
}

#[derive(Clone, Copy)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first triangle and count; inner: left child (right = left + 1) and count 0.
    first: u32,
    count: u32,
}

const LEAF_SIZE: usize = 4;

fn bounds(tris: &[[Vec3; 3]]) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for t in tris {
        for v in t {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    (lo, hi)
}

impl Bvh {
    /// Builds the hierarchy (median split on the longest axis of centroids).
    pub fn new(mesh: &crate::scene::Mesh) -> Self {
        let mut tris: Vec<[Vec3; 3]> = mesh
            .indices
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| Vec3::from(mesh.positions[t[k] as usize])))
            .collect();
        let mut nodes = Vec::with_capacity(tris.len() / 2 + 1);
        nodes.push(Node {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            first: 0,
            count: 0,
        });
        let n = tris.len();
        Self::build(&mut tris, &mut nodes, 0, 0, n);
        Self { tris, nodes }
    }

    fn build(tris: &mut [[Vec3; 3]], nodes: &mut Vec<Node>, node: usize, start: usize, end: usize) {
        let (lo, hi) = bounds(&tris[start..end]);
        nodes[node].min = lo;
        nodes[node].max = hi;
        if end - start <= LEAF_SIZE {
            nodes[node].first = start as u32;
            nodes[node].count = (end - start) as u32;
            return;
        }
        let centroid = |t: &[Vec3; 3]| (t[0] + t[1] + t[2]) / 3.0;
        let (clo, chi) = tris[start..end].iter().map(centroid).fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(a, b), c| (a.min(c), b.max(c)),
        );
        let ext = chi - clo;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = (start + end) / 2;
        tris[start..end].select_nth_unstable_by(mid - start, |a, b| {
            centroid(a)[axis].total_cmp(&centroid(b)[axis])
        });
        let left = nodes.len();
        nodes.push(Node {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            first: 0,
            count: 0,
        });
        nodes.push(Node {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            first: 0,
            count: 0,
        });
        nodes[node].first = left as u32;
        nodes[node].count = 0;
        Self::build(tris, nodes, left, start, mid);
        Self::build(tris, nodes, left + 1, mid, end);
    }

    /// Nearest hit within (t_min, t_max): (distance, geometric normal).
    pub fn hit(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec3)> {
        if self.tris.is_empty() {
            return None;
        }
        let inv = Vec3::ONE / d;
        let mut best = t_max;
        let mut normal = None;
        let mut stack = [0u32; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = self.nodes[stack[sp] as usize];
            let t0 = (node.min - o) * inv;
            let t1 = (node.max - o) * inv;
            let tn = t0.min(t1).max_element().max(t_min);
            let tf = t0.max(t1).min_element().min(best);
            if tn > tf {
                continue;
            }
            if node.count > 0 {
                for t in &self.tris[node.first as usize..(node.first + node.count) as usize] {
                    let e1 = t[1] - t[0];
                    let e2 = t[2] - t[0];
                    let p = d.cross(e2);
                    let det = e1.dot(p);
                    if det.abs() < 1e-12 {
                        continue;
                    }
                    let s = o - t[0];
                    let u = s.dot(p) / det;
                    if !(0.0..=1.0).contains(&u) {
                        continue;
                    }
                    let q = s.cross(e1);
                    let v = d.dot(q) / det;
                    if v < 0.0 || u + v > 1.0 {
                        continue;
                    }
                    let tt = e2.dot(q) / det;
                    if tt > t_min && tt < best {
                        best = tt;
                        normal = Some(e1.cross(e2));
                    }
                }
            } else if sp + 2 <= stack.len() {
                stack[sp] = node.first;
                stack[sp + 1] = node.first + 1;
                sp += 2;
            }
        }
        normal.map(|n| (best, n.normalize()))
    }
}

/// How to trace.
#[derive(Debug, Clone, Copy)]
pub struct TraceSettings {
    /// Hemisphere samples per pixel.
    pub samples: u32,
    /// Occlusion radius R (`f32::INFINITY` for none).
    pub radius: f32,
    /// How an occluder's distance weighs within R.
    pub falloff: Falloff,
    /// Seed of the per-pixel sample sequences.
    pub seed: u64,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

pub use crate::ao::Falloff;

/// The weight of a hit at `t` within `radius` under `falloff`.
fn falloff_weight(falloff: Falloff, t: f32, radius: f32) -> f32 {
    match falloff {
        _ if !radius.is_finite() => 1.0,
        Falloff::Quadratic => 1.0 - (t / radius).powi(2),
        Falloff::Hard => 1.0,
    }
}

fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// Visibility at point `p` with normal `n` (facing the viewer).
pub fn visibility(bvh: &Bvh, p: Vec3, n: Vec3, s: &TraceSettings, rng_seed: u64) -> f32 {
    let (t, b) = n.any_orthonormal_pair();
    let origin = p + n * 1e-4;
    let mut occlusion = 0.0f64;
    let mut state = rng_seed;
    for _ in 0..s.samples {
        state = splitmix(state);
        let u1 = (state >> 11) as f64 / (1u64 << 53) as f64;
        state = splitmix(state);
        let u2 = (state >> 11) as f64 / (1u64 << 53) as f64;
        // Cosine-weighted: a uniform disc point lifted to the hemisphere.
        let r = u1.sqrt();
        let phi = std::f64::consts::TAU * u2;
        let (x, y) = ((r * phi.cos()) as f32, (r * phi.sin()) as f32);
        let z = (1.0 - u1).max(0.0).sqrt() as f32;
        let dir = (t * x + b * y + n * z).normalize();
        if let Some((dist, _)) = bvh.hit(origin, dir, 0.0, s.radius) {
            occlusion += f64::from(falloff_weight(s.falloff, dist, s.radius).max(0.0));
        }
    }
    (1.0 - occlusion / f64::from(s.samples.max(1))) as f32
}

/// One traced pixel: visibility and the primary hit's distance along the view axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracedPixel {
    /// Ground-truth visibility.
    pub visibility: f32,
    /// Distance of the primary hit along the view axis (∞ for sky).
    pub depth: f32,
}

/// Ground truth for every pixel of a `width`×`height` image seen by
/// `camera` (with its view matrix). Deterministic for a given seed whatever
/// the thread count.
pub fn trace_image(
    bvh: &Bvh,
    camera: &Camera,
    width: u32,
    height: u32,
    s: &TraceSettings,
) -> Vec<TracedPixel> {
    trace_image_with_progress(bvh, camera, width, height, s, &|_, _| {})
}

/// [`trace_image`], calling `progress(rows_done, rows)` from the worker
/// threads as rows finish, so a tool can show how far it is (the library
/// itself never prints).
pub fn trace_image_with_progress(
    bvh: &Bvh,
    camera: &Camera,
    width: u32,
    height: u32,
    s: &TraceSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<TracedPixel> {
    let inv_view: Mat4 = camera.view_inverse();
    let eye = inv_view.transform_point3(Vec3::ZERO);
    let forward_world = inv_view
        .transform_vector3(Vec3::new(0.0, 0.0, camera.forward_sign()))
        .normalize();
    let rows_done = AtomicUsize::new(0);
    let threads = if s.threads == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        s.threads
    };
    let mut out = vec![
        TracedPixel {
            visibility: 1.0,
            depth: f32::INFINITY
        };
        (width * height) as usize
    ];
    let rows: Vec<&mut [TracedPixel]> = out.chunks_mut(width as usize).collect();
    let next_row = AtomicUsize::new(0);
    let rows = std::sync::Mutex::new(
        rows.into_iter()
            .enumerate()
            .map(|(i, r)| (i, Some(r)))
            .collect::<Vec<_>>(),
    );
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let y = next_row.fetch_add(1, Ordering::Relaxed);
                if y >= height as usize {
                    break;
                }
                let row = match rows.lock() {
                    Ok(mut r) => r[y].1.take(),
                    Err(_) => None,
                };
                let Some(row) = row else { break };
                for (x, px) in row.iter_mut().enumerate() {
                    let (nx, ny) = Camera::pixel_ndc(x as u32, y as u32, width, height);
                    let (o, d) = if camera.is_orthographic() {
                        let start =
                            camera.view_from_ndc(nx, ny, camera.forward_sign() * camera.near());
                        (inv_view.transform_point3(start), forward_world)
                    } else {
                        let through = inv_view.transform_point3(camera.view_position(nx, ny, 0.5));
                        (eye, (through - eye).normalize())
                    };
                    if let Some((t, n)) = bvh.hit(o, d, 0.0, f32::INFINITY) {
                        let p = o + d * t;
                        let n = if n.dot(d) > 0.0 { -n } else { n };
                        let seed = splitmix(s.seed ^ splitmix(((y as u64) << 32) | x as u64));
                        let view_p = camera.view().transform_point3(p);
                        *px = TracedPixel {
                            visibility: visibility(bvh, p, n, s, seed),
                            depth: camera.forward_sign() * view_p.z,
                        };
                    }
                }
                let done = rows_done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(done, height as usize);
            });
        }
    });
    out
}
