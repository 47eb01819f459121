//! Ambient-occlusion nodes and their shared inputs.

mod blur;
mod cacao;
mod camera;
mod gtao;
mod hbao;
mod inputs;
mod linearize;
mod noise;
mod noise_texture;
mod ssao;

pub use crate::reference::normals::{NormalEncoding, NormalQuality};
pub use blur::Blur;
pub use cacao::{Cacao, CacaoImages, CacaoQuality, CacaoSettings, CacaoShape};
pub use camera::{Camera, DepthConvention};
pub use gtao::{Gtao, GtaoQuality, GtaoSettings, GTAO_DISOCCLUSION_TOLERANCE, GTAO_MIPS};
pub use hbao::{Hbao, HbaoSettings};
pub use inputs::{normal_encoding, output_module, AoInputs, NormalInput, NormalSpace};
pub use linearize::{Linearize, DEPTH_INPUT_FORMATS};
pub use noise::*;
pub use noise_texture::{noise_offset, NOISE_SIZE};
pub use ssao::{NoiseKind, Ssao, SsaoQuality, SsaoSettings};
