//! Shared set-up of the device tests: every test runs on the selected device
//! (lavapipe in CI) with validation and synchronization validation on, and
//! fails on any message.
#![allow(dead_code)]

use ash::vk;
use vkao::gpu::Image;
use vkao::graph::{Access, ImageDesc};
use vkao::{Gpu, GpuConfig};

/// A validated context; panics (the test fails) if none can be made.
pub fn gpu() -> Gpu {
    match Gpu::new(&GpuConfig::validated()) {
        Ok(g) => g,
        Err(e) => panic!("device tests need Vulkan with VK_LAYER_KHRONOS_validation (lavapipe: mesa-vulkan-drivers, vulkan-validationlayers): {e}"),
    }
}

/// Fails the test if validation said anything.
pub fn assert_clean(gpu: &Gpu) {
    let r = gpu.validation_log().report();
    assert!(r.is_clean(), "validation messages:\n{r}");
}

/// Deterministic pseudo-random floats in [lo, hi): xorshift, seeded per test.
pub fn random_f32(seed: u64, n: usize, lo: f32, hi: f32) -> Vec<f32> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            lo + (hi - lo) * ((s >> 40) as f32 / (1u64 << 24) as f32)
        })
        .collect()
}

pub fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

pub fn bytes_f32(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// An R32F image holding `values`, left in ComputeSampledRead.
pub fn r32f_input(gpu: &Gpu, name: &str, w: u32, h: u32, values: &[f32]) -> Image {
    let img = Image::new(
        gpu,
        name,
        ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )
    .expect("create input");
    img.upload(
        &f32_bytes(values),
        Access::Nothing,
        Access::ComputeSampledRead,
    )
    .expect("upload input");
    img
}

/// An R32F storage image to receive a result and be read back.
pub fn r32f_output(gpu: &Gpu, name: &str, w: u32, h: u32) -> Image {
    Image::new(
        gpu,
        name,
        ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT),
        vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::SAMPLED,
    )
    .expect("create output")
}
