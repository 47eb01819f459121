//! Linear view depth from hardware depth, the CPU twin of glsl/linearize.comp.

use crate::ao::Camera;
use glam::Vec4;

/// Linearizes a row-major `width`×`height` hardware-depth image; sky and
/// NaN texels become +∞, as the GPU node writes them.
pub fn linearize_depth(camera: &Camera, depth: &[f32], width: u32, height: u32) -> Vec<f32> {
    let mut out = Vec::with_capacity(depth.len());
    for y in 0..height {
        for x in 0..width {
            let d = depth[(y * width + x) as usize];
            let (nx, ny) = Camera::pixel_ndc(x, y, width, height);
            out.push(camera.linear_depth(nx, ny, d));
        }
    }
    out
}

/// View z of pixel (x, y) of a `w`×`h` depth image as the GTAO prefilter
/// and CACAO's prepare pass compute it (inverse projection rows, reciprocal
/// size): their twins round exactly as those shaders do.
pub(crate) struct PixelViewZ<'a> {
    camera: &'a Camera,
    rows: [Vec4; 2],
    inv: (f32, f32),
}

impl<'a> PixelViewZ<'a> {
    pub(crate) fn new(camera: &'a Camera, w: u32, h: u32) -> Self {
        Self {
            camera,
            rows: camera.linearize_rows(),
            inv: (1.0 / w as f32, 1.0 / h as f32),
        }
    }

    /// +∞ for sky.
    pub(crate) fn at(&self, x: f32, y: f32, d: f32) -> f32 {
        if self.camera.is_sky(d) {
            return f32::INFINITY;
        }
        let [rz, rw] = self.rows;
        let ndc = Vec4::new(
            (x + 0.5) * self.inv.0 * 2.0 - 1.0,
            (y + 0.5) * self.inv.1 * 2.0 - 1.0,
            d,
            1.0,
        );
        self.camera.forward_sign() * rz.dot(ndc) / rw.dot(ndc)
    }
}
