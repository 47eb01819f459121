//! Nodes more than one technique uses: depth linearization, the blurs,
//! de-interleaving and the importance map.

mod blur;
mod importance;
mod interleave;
mod linearize;

pub(crate) use blur::add_blur;
pub use blur::Blur;
pub use importance::ImportanceMap;
pub(crate) use interleave::half;
pub use interleave::Deinterleave;
pub use linearize::{Linearize, DEPTH_INPUT_FORMATS};
