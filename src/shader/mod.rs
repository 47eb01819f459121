//! SPIR-V, device-free: the modules embedded from spirv/, their
//! reflection, their typed interfaces (generated from it by `codegen` and checked in),
//! the registry of replacements and use counts, and (feature `shaderc`)
//! compiling glsl/ again. Pipelines built from the modules are
//! `exec`'s.

#[cfg(feature = "codegen")]
pub mod codegen;
#[cfg(feature = "shaderc")]
pub mod compile;
pub mod interface;
mod manifest;
pub mod reflect;
mod registry;

#[cfg(feature = "shaderc")]
pub use compile::{HotReload, Reloaded};
pub use interface::Module;
pub use manifest::{manifest, ManifestEntry, MANIFEST};
pub use registry::{ModuleBytes, ShaderRegistry, ShaderUse};

use crate::error::{Error, Result};

include!("generated/modules.rs");

/// The embedded SPIR-V of module `name` (a file stem in spirv/).
pub fn module(name: &str) -> Result<&'static [u8]> {
    MODULES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, b)| *b)
        .ok_or_else(|| Error::Shader {
            module: name.to_owned(),
            problem: if manifest(MANIFEST)
                .iter()
                .any(|e| e.harness && e.name == name)
            {
                "a test or benchmark shader, embedded only with feature `harness`".to_owned()
            } else {
                format!(
                    "no such module; embedded modules are: {}",
                    module_names().collect::<Vec<_>>().join(", ")
                )
            },
        })
}

/// Names of every embedded module.
pub fn module_names() -> impl Iterator<Item = &'static str> {
    MODULES.iter().map(|(n, _)| *n)
}
