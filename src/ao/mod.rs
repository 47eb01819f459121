//! Ambient-occlusion nodes and their shared inputs.

mod camera;
mod linearize;

pub use camera::{Camera, DepthConvention};
pub use linearize::Linearize;
