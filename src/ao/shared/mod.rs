//! Nodes more than one technique uses: depth linearization, the blurs,
//! de-interleaving, the importance map and half-resolution evaluation.

mod blur;
mod half_resolution;
mod importance;
mod interleave;
mod linearize;

pub(crate) use blur::add_blur;
pub use blur::Blur;
pub use half_resolution::HalfResolution;
pub use importance::ImportanceMap;
pub(crate) use interleave::half;
pub use interleave::Deinterleave;
pub use linearize::{Linearize, DEPTH_INPUT_FORMATS};
