//! The blue-noise texture the AO passes sample, and its per-frame offset.

use super::noise::{blue_noise_rg8, r2};
use crate::gpu::Image;
use crate::graph::{Access, ImageDesc};
use crate::reference::ssao::NoiseTexture;
use crate::{Gpu, Result};
use ash::vk;

/// Side of the noise textures.
pub const NOISE_SIZE: u32 = 64;

/// A 64×64 RG8 void-and-cluster texture on the device, with its bytes kept
/// for the CPU twins.
#[derive(Debug)]
pub(crate) struct BlueNoiseImage {
    pub image: Image,
    bytes: Vec<u8>,
}

impl BlueNoiseImage {
    /// Generates the noise for `seed` and uploads it.
    pub fn new(gpu: &Gpu, name: &str, seed: u64) -> Result<Self> {
        let bytes = blue_noise_rg8(NOISE_SIZE, seed);
        let image = Image::new(
            gpu,
            name,
            ImageDesc::new_2d(NOISE_SIZE, NOISE_SIZE, vk::Format::R8G8_UNORM),
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        )?;
        image.upload(&bytes, Access::Nothing, Access::ComputeSampledRead)?;
        Ok(Self { image, bytes })
    }

    /// The texture as the shaders read it.
    pub fn texture(&self) -> NoiseTexture {
        NoiseTexture::from_rg8(NOISE_SIZE, &self.bytes)
    }
}

/// Pixel offset into the noise for `frame` (R2 sequence, so successive
/// frames see well-spread rotations).
pub fn noise_offset(frame: u32) -> (u32, u32) {
    let [x, y] = r2(frame);
    (
        ((x * NOISE_SIZE as f32) as u32) % NOISE_SIZE,
        ((y * NOISE_SIZE as f32) as u32) % NOISE_SIZE,
    )
}
