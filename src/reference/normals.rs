//! View-space positions and normals from depth, the CPU twin of
//! glsl/common/normals.glsl.

use crate::ao::Camera;
pub use crate::ao::{NormalEncoding, NormalQuality};
use glam::{Vec3, Vec4};

/// Hardware depth as the GPU reads it, plus the camera that made it.
#[derive(Debug, Clone, Copy)]
pub struct DepthView<'a> {
    /// The camera.
    pub camera: &'a Camera,
    /// Row-major hardware depth.
    pub depth: &'a [f32],
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl DepthView<'_> {
    /// Hardware depth at a pixel clamped into the image.
    pub fn depth_at(&self, x: i32, y: i32) -> f32 {
        let x = x.clamp(0, self.width as i32 - 1) as u32;
        let y = y.clamp(0, self.height as i32 - 1) as u32;
        self.depth[(y * self.width + x) as usize]
    }

    /// NDC of pixel (x, y), computed as the shaders do.
    pub fn ndc(&self, x: i32, y: i32) -> (f32, f32) {
        let inv = (1.0 / self.width as f32, 1.0 / self.height as f32);
        (
            (x as f32 + 0.5) * inv.0 * 2.0 - 1.0,
            (y as f32 + 0.5) * inv.1 * 2.0 - 1.0,
        )
    }

    /// View-space position of a pixel (clamped), `w = 0` for sky.
    pub fn position_at(&self, x: i32, y: i32) -> Vec4 {
        let (cx, cy) = (
            x.clamp(0, self.width as i32 - 1),
            y.clamp(0, self.height as i32 - 1),
        );
        let d = self.depth_at(cx, cy);
        if self.camera.is_sky(d) {
            return Vec4::ZERO;
        }
        let z = self.camera.view_z(d);
        let (nx, ny) = self.ndc(cx, cy);
        self.camera.view_from_ndc(nx, ny, z).extend(1.0)
    }

    fn inside(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && x < self.width as i32 && y < self.height as i32
    }
}

fn face_viewer(camera: &Camera, n: Vec3, v: Vec3) -> Vec3 {
    if n.dot(camera.to_eye(v)) < 0.0 {
        -n
    } else {
        n
    }
}

fn pick_positive(
    view: &DepthView<'_>,
    quality: NormalQuality,
    p: (i32, i32),
    dir: (i32, i32),
    c: Vec4,
    prev: Vec4,
    next: Vec4,
) -> bool {
    let has_prev = prev.w > 0.0 && view.inside(p.0 - dir.0, p.1 - dir.1);
    let has_next = next.w > 0.0 && view.inside(p.0 + dir.0, p.1 + dir.1);
    if !has_prev || !has_next {
        return has_next;
    }
    match quality {
        NormalQuality::Low => (if dir.0 != 0 { p.0 } else { p.1 }) & 1 == 0,
        NormalQuality::Medium => (next.z - c.z).abs() <= (prev.z - c.z).abs(),
        NormalQuality::High => {
            let prev2 = view.position_at(p.0 - 2 * dir.0, p.1 - 2 * dir.1);
            let next2 = view.position_at(p.0 + 2 * dir.0, p.1 + 2 * dir.1);
            let e_prev = if prev2.w > 0.0 {
                (2.0 * prev.z - prev2.z - c.z).abs()
            } else {
                1e30
            };
            let e_next = if next2.w > 0.0 {
                (2.0 * next.z - next2.z - c.z).abs()
            } else {
                1e30
            };
            e_next <= e_prev
        }
    }
}

/// The normal the shaders rebuild at pixel (x, y) whose position is `c`.
pub fn reconstruct_normal(
    view: &DepthView<'_>,
    quality: NormalQuality,
    x: i32,
    y: i32,
    c: Vec4,
) -> Vec3 {
    let camera = view.camera;
    let l = view.position_at(x - 1, y);
    let r = view.position_at(x + 1, y);
    let u = view.position_at(x, y - 1);
    let d = view.position_at(x, y + 1);
    let ok_h = (l.w > 0.0 && x > 0) || (r.w > 0.0 && x + 1 < view.width as i32);
    let ok_v = (u.w > 0.0 && y > 0) || (d.w > 0.0 && y + 1 < view.height as i32);
    if !ok_h || !ok_v {
        return camera.to_eye(c.truncate());
    }
    let delta = |c: Vec4, prev: Vec4, next: Vec4, positive: bool| {
        if positive {
            (next - c).truncate()
        } else {
            (c - prev).truncate()
        }
    };
    let h = delta(
        c,
        l,
        r,
        pick_positive(view, quality, (x, y), (1, 0), c, l, r),
    );
    let v = delta(
        c,
        u,
        d,
        pick_positive(view, quality, (x, y), (0, 1), c, u, d),
    );
    let n = h.cross(v);
    let len = n.length();
    if len > 0.0 {
        face_viewer(camera, n / len, c.truncate())
    } else {
        camera.to_eye(c.truncate())
    }
}

/// Normals of every pixel (`None` for sky).
pub fn reconstruct_normals(view: &DepthView<'_>, quality: NormalQuality) -> Vec<Option<Vec3>> {
    let mut out = Vec::with_capacity((view.width * view.height) as usize);
    for y in 0..view.height as i32 {
        for x in 0..view.width as i32 {
            let c = view.position_at(x, y);
            out.push((c.w > 0.0).then(|| reconstruct_normal(view, quality, x, y, c)));
        }
    }
    out
}

fn oct_decode(e: (f32, f32)) -> Vec3 {
    let mut n = Vec3::new(e.0, e.1, 1.0 - e.0.abs() - e.1.abs());
    if n.z < 0.0 {
        let sx = if n.x >= 0.0 { 1.0 } else { -1.0 };
        let sy = if n.y >= 0.0 { 1.0 } else { -1.0 };
        let (x, y) = ((1.0 - n.y.abs()) * sx, (1.0 - n.x.abs()) * sy);
        n.x = x;
        n.y = y;
    }
    n
}

/// Octahedral encoding of a unit normal to [-1, 1]² (the inverse of the decode).
pub fn oct_encode(n: Vec3) -> (f32, f32) {
    let n = n / (n.x.abs() + n.y.abs() + n.z.abs());
    if n.z >= 0.0 {
        (n.x, n.y)
    } else {
        let sx = if n.x >= 0.0 { 1.0 } else { -1.0 };
        let sy = if n.y >= 0.0 { 1.0 } else { -1.0 };
        ((1.0 - n.y.abs()) * sx, (1.0 - n.x.abs()) * sy)
    }
}

/// Decodes a texel as the shaders do.
pub fn decode_normal(encoding: NormalEncoding, t: [f32; 4]) -> Vec3 {
    let n = match encoding {
        NormalEncoding::Raw => Vec3::new(t[0], t[1], t[2]),
        NormalEncoding::Unorm => Vec3::new(t[0], t[1], t[2]) * 2.0 - 1.0,
        NormalEncoding::OctahedralSnorm => oct_decode((t[0], t[1])),
        NormalEncoding::OctahedralUnorm => oct_decode((t[0] * 2.0 - 1.0, t[1] * 2.0 - 1.0)),
    };
    let len = n.length();
    if len > 0.0 {
        n / len
    } else {
        Vec3::Z
    }
}
