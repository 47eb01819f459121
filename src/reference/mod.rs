//! CPU versions of the GPU math. Never touches Vulkan: tests and tools
//! compare the GPU's output with these.

mod linearize;

pub use linearize::linearize_depth;
