//! Device-free tests: frame-graph plans and their checker, dispatch
//! bindings checked against reflection at compile, normal
//! reconstruction and camera conventions on the CPU reference, the ray
//! tracer, scenes and OBJ loading, the generated shader interface and the
//! committed SPIR-V. None of them opens a Vulkan device, so this binary runs
//! anywhere (spirv-val aside).
//!
//! One binary with a module per file because every test binary links the
//! whole library, about ten seconds each.

#[path = "../common/mod.rs"]
mod common;

mod bindings;
mod graph_plan;
mod image_limits;
mod normals_and_cameras;
mod raytrace;
mod scene;
mod shader_interface;
mod spirv;
mod technique_files;
