//! Ambient-occlusion nodes: the one technique table ([`Techniques`],
//! [`AoSettings`], [`Preset`]), one folder per technique with its settings
//! and passes, the nodes several share (`shared`), and their inputs.

mod cacao;
mod camera;
mod falloff;
mod gtao;
mod hbao;
mod inputs;
mod noise;
mod noise_texture;
mod normals;
mod requirements;
mod shared;
mod ssao;
mod technique;

pub use cacao::{Cacao, CacaoImages, CacaoQuality, CacaoSettings, CacaoShape};
pub use camera::{Camera, DepthConvention};
pub use falloff::Falloff;
pub use gtao::{Gtao, GtaoMode, GtaoQuality, GtaoSettings, GTAO_DISOCCLUSION_TOLERANCE, GTAO_MIPS};
pub use hbao::{Hbao, HbaoQuality, HbaoSettings, HBAO_RAW_FORMAT};
pub(crate) use inputs::output_variant;
pub use inputs::{normal_encoding, output_format, AoInputs, NormalInput, NormalSpace};
// The noise generators are the shaders' twins: the harness's CPU
// references and tests read them; engines have no use for them.
#[cfg(feature = "harness")]
pub use noise::{blue_noise_rg8, interleaved_gradient_noise};
pub use noise_texture::{noise_offset, NoiseKind, NoiseTexture, NOISE_SIZE};
pub use normals::{NormalEncoding, NormalQuality};
pub use requirements::{
    requirements, ImageRequirement, Requirements, NORMAL_INPUT_FORMATS, OUTPUT_FORMATS,
};
pub use shared::{
    Blur, Deinterleave, HalfResolution, ImportanceMap, Linearize, DEPTH_INPUT_FORMATS,
};
pub use ssao::{Ssao, SsaoQuality, SsaoSettings};
pub use technique::{AoSettings, Preset, Technique, Techniques};

/// The entry of `all` whose name is `s`. The error lists the names from the
/// same table the lookup uses, so the message cannot fall out of step.
pub(crate) fn parse_named<T: Copy>(
    s: &str,
    all: &[T],
    name: fn(T) -> &'static str,
    what: &'static str,
) -> crate::error::Result<T> {
    all.iter()
        .copied()
        .find(|&v| name(v) == s)
        .ok_or_else(|| crate::error::Error::InvalidInput {
            what,
            problem: format!(
                "'{s}' is not one of {}",
                all.iter().map(|&v| name(v)).collect::<Vec<_>>().join(", ")
            ),
        })
}
