//! Tests on a Vulkan device (lavapipe in CI), all under validation with
//! synchronization validation on: each technique's passes against its CPU
//! twin, the frame graph executed, embedding in an engine's device, the
//! G-buffer pass, robustness, snapshots of plans and images, threads on one
//! device, a long run, and hot reload (feature `shaderc`).
//!
//! One binary with a module per file because every test binary links the
//! whole library, about ten seconds each. Every test still makes its own
//! `Gpu`, so sharing a process shares no device state.

#[path = "../common/mod.rs"]
mod common;

mod cacao;
mod concurrency;
mod embed;
mod gbuffer;
mod graph;
mod gtao;
mod half_resolution;
mod hbao;
// Recompiles GLSL at run time, which only the `shaderc` feature can do.
#[cfg(feature = "shaderc")]
mod hot_reload;
mod limits;
mod linearize;
mod long_run;
mod requirements;
mod robustness;
mod snapshots;
mod ssao;
