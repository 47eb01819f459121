//! GLSL to SPIR-V with shaderc (feature `shaderc`): regenerating spirv/,
//! checking it is not stale, and compiling changed sources at run time.

use super::manifest::{manifest, ManifestEntry};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

fn shader_err(module: &str, problem: impl Into<String>) -> Error {
    Error::Shader {
        module: module.to_owned(),
        problem: problem.into(),
    }
}

/// Compiles one shader (stage from the extension: .vert, .frag, else
/// compute) from `glsl_dir/source` with `defines`.
/// `#include "x"` resolves against the including file's folder, then
/// `glsl_dir`. Returns little-endian SPIR-V bytes.
pub fn compile_file(
    glsl_dir: &Path,
    source: &str,
    defines: &[(String, String)],
) -> Result<Vec<u8>> {
    let path = glsl_dir.join(source);
    let text = std::fs::read_to_string(&path).map_err(|e| Error::Io {
        what: "reading shader source",
        path: path.clone(),
        source: e,
    })?;
    if text.contains('\0') {
        return Err(shader_err(source, "the source contains a NUL byte"));
    }
    let compiler = shaderc::Compiler::new().map_err(|e| shader_err(source, e.to_string()))?;
    let mut options =
        shaderc::CompileOptions::new().map_err(|e| shader_err(source, e.to_string()))?;
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    for (k, v) in defines {
        options.add_macro_definition(k, Some(v));
    }
    let root = glsl_dir.to_path_buf();
    options.set_include_callback(move |requested, _kind, requester, _depth| {
        let from = Path::new(requester)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| root.clone());
        let candidates = [from.join(requested), root.join(requested)];
        for c in candidates {
            if let Ok(content) = std::fs::read_to_string(&c) {
                if content.contains('\0') {
                    return Err(format!("{} contains a NUL byte", c.display()));
                }
                return Ok(shaderc::ResolvedInclude {
                    resolved_name: c.display().to_string(),
                    content,
                });
            }
        }
        Err(format!(
            "cannot find include '{requested}' next to '{requester}' or in {}",
            root.display()
        ))
    });
    let name = path.display().to_string();
    let kind = match path.extension().and_then(|e| e.to_str()) {
        Some("vert") => shaderc::ShaderKind::Vertex,
        Some("frag") => shaderc::ShaderKind::Fragment,
        _ => shaderc::ShaderKind::Compute,
    };
    let artifact = compiler
        .compile_into_spirv(&text, kind, &name, "main", Some(&options))
        .map_err(|e| shader_err(source, e.to_string()))?;
    Ok(artifact.as_binary_u8().to_vec())
}

/// Compiles every entry of `glsl_dir/modules.txt`: (entry, SPIR-V bytes).
pub fn compile_manifest(glsl_dir: &Path) -> Result<Vec<(ManifestEntry, Vec<u8>)>> {
    let path = glsl_dir.join("modules.txt");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::Io {
        what: "reading the shader manifest",
        path,
        source: e,
    })?;
    manifest(&text)
        .into_iter()
        .map(|e| {
            let bytes = compile_file(glsl_dir, &e.source, &e.defines)?;
            Ok((e, bytes))
        })
        .collect()
}

/// The crate's own glsl/ and spirv/ folders (for the generator and tests).
pub fn crate_dirs() -> (PathBuf, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    (root.join("glsl"), root.join("spirv"))
}
