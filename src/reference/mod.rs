//! CPU versions of the GPU math. Never touches Vulkan: tests and tools
//! compare the GPU's output with these.

pub mod blur;
pub mod cacao;
pub mod gtao;
pub mod half_resolution;
pub mod hbao;
mod linearize;
pub mod metrics;
pub mod normals;
pub mod raytrace;
pub mod ssao;

pub use linearize::linearize_depth;
pub(crate) use linearize::PixelViewZ;

/// An IEEE half-float as f32, for reading back R16F / RGBA16F images.
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = (h >> 10) & 0x1f;
    let man = (h & 0x3ff) as f32;
    match exp {
        0 => sign * man * 2f32.powi(-24),
        31 if man == 0.0 => sign * f32::INFINITY,
        31 => f32::NAN,
        e => sign * (1.0 + man / 1024.0) * 2f32.powi(e as i32 - 15),
    }
}
