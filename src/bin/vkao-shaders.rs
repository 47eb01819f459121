//! Regenerates spirv/ from glsl/ (the list in glsl/modules.txt).
//!
//! `cargo run --features shaderc --bin vkao-shaders` — writes every module,
//! removes .spv files no longer listed, regenerates the checked-in shader
//! interfaces (src/shader/generated/) and prints what changed. Each file
//! is written whole or not at all, so a failed run never leaves a truncated
//! .spv for the library to embed. A stdout closed by its reader drops the
//! remaining lines but not the work, like the examples: stopping at the
//! closed pipe would leave modules unwritten behind a status of 0.

// The command-line convention the examples follow too.
use vkao::cli as args;

use std::io::Write;
use std::process::ExitCode;

/// Regenerates spirv/ from glsl/ (the modules glsl/modules.txt lists): writes
/// every module whole or not at all, removes .spv files no longer listed,
/// and prints what changed.
#[derive(clap::Parser, Debug)]
#[command(name = "vkao-shaders", version)]
struct Args {}

fn main() -> ExitCode {
    if let Err(status) = args::parse::<Args>("vkao-shaders") {
        return status;
    }
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure(e)) => {
            // Nowhere left to report a failure to write to stderr.
            let _ = writeln!(std::io::stderr(), "vkao-shaders: {e}");
            ExitCode::FAILURE
        }
    }
}

struct Failure(String);

impl<E: std::fmt::Display> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure(e.to_string())
    }
}

/// One line to stdout, or the reason it could not be written.
fn say(text: std::fmt::Arguments) -> Result<(), Failure> {
    vkao::cli::line(text).map_err(|e| Failure(e.to_string()))
}

fn run() -> Result<(), Failure> {
    let (glsl, spirv) = vkao::shader::compile::crate_dirs();
    let modules = vkao::shader::compile::compile_manifest(&glsl)?;
    std::fs::create_dir_all(&spirv)
        .map_err(|e| format!("cannot create {}: {e}", spirv.display()))?;
    let mut wanted = std::collections::BTreeSet::new();
    for (entry, bytes) in &modules {
        let path = spirv.join(format!("{}.spv", entry.name));
        wanted.insert(path.clone());
        let old = std::fs::read(&path).ok();
        if old.as_deref() == Some(bytes.as_slice()) {
            continue;
        }
        vkao::fs::write_bytes_atomically(&path, bytes)?;
        say(format_args!(
            "{} {}",
            if old.is_some() { "updated" } else { "created" },
            path.display()
        ))?;
    }
    if let Ok(rd) = std::fs::read_dir(&spirv) {
        for e in rd.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "spv") && !wanted.contains(&p) {
                std::fs::remove_file(&p)
                    .map_err(|err| format!("cannot remove {}: {err}", p.display()))?;
                say(format_args!("removed {}", p.display()))?;
            }
        }
    }
    let root = spirv.parent().unwrap_or(&spirv).to_path_buf();
    for path in vkao::shader::codegen::write_generated(&root)? {
        say(format_args!("updated {}", path.display()))?;
    }
    say(format_args!(
        "{} module(s) up to date in {}",
        modules.len(),
        spirv.display()
    ))
}
