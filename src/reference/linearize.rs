//! Linear view depth from hardware depth, the CPU twin of glsl/linearize.comp.

use crate::ao::Camera;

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
