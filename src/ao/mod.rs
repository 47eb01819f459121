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

/// The entry of `all` whose name is `s`. The error lists the names from the
/// same table the lookup uses, so the message cannot fall out of step.
pub(crate) fn parse_named<T: Copy>(
    s: &str,
    all: &[T],
    name: fn(T) -> &'static str,
    what: &'static str,
) -> crate::Result<T> {
    all.iter()
        .copied()
        .find(|&v| name(v) == s)
        .ok_or_else(|| crate::Error::InvalidInput {
            what,
            problem: format!(
                "'{s}' is not one of {}",
                all.iter().map(|&v| name(v)).collect::<Vec<_>>().join(", ")
            ),
        })
}
