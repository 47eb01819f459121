//! Embeds every module in spirv/ so the library needs no files at run time,
//! and generates each module's typed interface (`shader::interface`) from
//! its reflection, named from its GLSL source.
//!
//! The .spv files are stripped, so numbers (bindings, spec ids, offsets,
//! sizes) come from the SPIR-V and names from glsl/. Every number the
//! SPIR-V has must find its name, and the GLSL push block must agree with
//! the reflected one member by member, or the build fails: a generated
//! interface that silently disagreed with its shader would be worse than
//! the hand-typed one it replaces.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

// The library's own reflection and manifest parser, so the generator reads
// the SPIR-V and modules.txt exactly as the run-time code does.
#[allow(dead_code)]
#[path = "src/shader/reflect/mod.rs"]
mod reflect;

#[allow(dead_code)]
#[path = "src/shader/manifest.rs"]
mod manifest;

use manifest::ManifestEntry;
use reflect::{DescriptorKind, Reflection, ScalarKind, SpecValue};

// The generator itself, by concern; it lives beside the code it describes
// but is compiled only into this build script.
#[path = "src/shader/codegen/describe.rs"]
mod describe;
#[path = "src/shader/codegen/emit.rs"]
mod emit;
#[path = "src/shader/codegen/glsl.rs"]
mod glsl;
#[path = "src/shader/codegen/names.rs"]
mod names;

use describe::*;
use emit::*;
use glsl::*;
use names::*;

/// Defines that pick a module's output format; modules that differ only in
/// these form one family for `Module::with_output`.
pub(crate) const OUTPUT_DEFINES: [&str; 4] = ["OUT_R8", "OUT_R16F", "OUT_ALPHA", "OUT_PACKED"];

/// `OutputFormat` variants and the define that selects each.
pub(crate) const OUTPUT_FORMATS: [(&str, &str, &str); 3] = [
    ("R8", "OUT_R8", "single-channel UNORM8 (`r8`)"),
    ("R16f", "OUT_R16F", "single-channel half float (`r16f`)"),
    ("Alpha", "OUT_ALPHA", "RGBA8 with the AO in alpha"),
];

fn main() {
    println!("cargo:rerun-if-changed=spirv");
    println!("cargo:rerun-if-changed=glsl");
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let spirv_dir = root.join("spirv");
    let glsl_dir = root.join("glsl");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));

    let entries = manifest::manifest(
        &std::fs::read_to_string(glsl_dir.join("modules.txt")).expect("read glsl/modules.txt"),
    );
    let mut sources = BTreeMap::new();
    let modules: Vec<Described> = entries
        .iter()
        .map(|entry| {
            let glsl = sources
                .entry(entry.source.clone())
                .or_insert_with(|| parse_glsl(&glsl_dir, &entry.source));
            describe(entry, glsl, &spirv_dir)
        })
        .collect();

    write(
        &out_dir.join("spirv_modules.rs"),
        &embedded_modules(&modules, &spirv_dir),
    );
    write(&out_dir.join("shader_interface.rs"), &interface(&modules));
}

pub(crate) fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
}
