//! GLSL to SPIR-V with shaderc (feature `shaderc`): regenerating spirv/,
//! checking it is not stale, and compiling changed sources at run time.

use super::manifest::{manifest, ManifestEntry};
use crate::error::{Error, Result};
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
    // Vulkan 1.2 (SPIR-V 1.5): the modules must also load on 1.2 devices,
    // which is what RenderDoc 1.24 presents; nothing here needs SPIR-V 1.6.
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_2 as u32,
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

/// Hot reload: watches a glsl/ folder and, on `poll`, recompiles the
/// modules whose sources changed and replaces them on the device
/// ([`ShaderRegistry::replace_module`](super::ShaderRegistry::replace_module)); the techniques pick
/// up the new pipelines on their next frame. A change to a file that is not
/// a module's own source (an include, modules.txt) recompiles every module.
/// A module that fails to compile keeps its previous SPIR-V; its event
/// carries the compiler's message.
#[derive(Debug)]
pub struct HotReload {
    glsl_dir: PathBuf,
    seen: std::collections::HashMap<PathBuf, u64>,
}

/// One module recompiled by [`HotReload::poll`].
#[derive(Debug)]
pub struct Reloaded {
    /// The module (file stem in spirv/).
    pub module: String,
    /// `Ok` once the device uses the new SPIR-V; the compiler's (or the
    /// device's) complaint otherwise, the previous pipeline staying.
    pub result: Result<()>,
}

impl HotReload {
    /// Starts watching `glsl_dir` (its current contents count as seen).
    pub fn new(glsl_dir: impl Into<PathBuf>) -> Result<Self> {
        let glsl_dir = glsl_dir.into();
        if !glsl_dir.join("modules.txt").is_file() {
            return Err(Error::InvalidInput {
                what: "hot-reload folder",
                problem: format!(
                    "{} has no modules.txt; point it at a copy of vkao's glsl/",
                    glsl_dir.display()
                ),
            });
        }
        let seen = fingerprints(&glsl_dir)?;
        Ok(Self { glsl_dir, seen })
    }

    /// The watched folder.
    pub fn glsl_dir(&self) -> &Path {
        &self.glsl_dir
    }

    /// Recompiles what changed since the last poll; empty when nothing did.
    pub fn poll(&mut self, shaders: &super::ShaderRegistry) -> Result<Vec<Reloaded>> {
        let now = fingerprints(&self.glsl_dir)?;
        let changed: Vec<PathBuf> = now
            .iter()
            .filter(|(p, h)| self.seen.get(*p) != Some(h))
            .map(|(p, _)| p.clone())
            .chain(self.seen.keys().filter(|p| !now.contains_key(*p)).cloned())
            .collect();
        self.seen = now;
        if changed.is_empty() {
            return Ok(Vec::new());
        }
        let path = self.glsl_dir.join("modules.txt");
        let text = std::fs::read_to_string(&path).map_err(|e| Error::Io {
            what: "reading the shader manifest",
            path,
            source: e,
        })?;
        let all = manifest(&text);
        // A listed source is a module's, not an include; harness shaders
        // are not embedded without the feature, so nothing of theirs is
        // replaced.
        let is_source = |p: &PathBuf| all.iter().any(|e| self.glsl_dir.join(&e.source) == *p);
        let entries: Vec<_> = all
            .iter()
            .filter(|e| !e.harness || cfg!(feature = "harness"))
            .collect();
        let everything = changed.iter().any(|p| !is_source(p));
        Ok(entries
            .iter()
            .filter(|e| everything || changed.contains(&self.glsl_dir.join(&e.source)))
            .map(|e| Reloaded {
                module: e.name.clone(),
                result: compile_file(&self.glsl_dir, &e.source, &e.defines)
                    .and_then(|bytes| shaders.replace_module(&e.name, bytes)),
            })
            .collect())
    }
}

/// A content hash of every file under `dir` (recursively).
fn fingerprints(dir: &Path) -> Result<std::collections::HashMap<PathBuf, u64>> {
    use std::hash::{Hash, Hasher};
    let mut out = std::collections::HashMap::new();
    let mut stack = vec![dir.to_path_buf()];
    // Linked folders are followed (a linked common/ is watched too), each
    // real folder once, so a link cycle ends.
    let mut visited = std::collections::HashSet::new();
    while let Some(d) = stack.pop() {
        if !visited.insert(std::fs::canonicalize(&d).unwrap_or_else(|_| d.clone())) {
            continue;
        }
        let entries = std::fs::read_dir(&d).map_err(|e| Error::Io {
            what: "listing the shader folder",
            path: d.clone(),
            source: e,
        })?;
        for entry in entries.flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Ok(bytes) = std::fs::read(&p) {
                let mut h = std::collections::hash_map::DefaultHasher::new();
                bytes.hash(&mut h);
                out.insert(p, h.finish());
            }
        }
    }
    Ok(out)
}
