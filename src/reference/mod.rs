//! CPU versions of the GPU math. Never touches Vulkan: tests and tools
//! compare the GPU's output with these.

pub mod blur;
mod linearize;
pub mod normals;
pub mod ssao;

pub use linearize::linearize_depth;
