//! Regenerates spirv/ from glsl/ (the list in glsl/modules.txt).
//!
//! `cargo run --features shaderc --bin vkao-shaders` — writes every module,
//! removes .spv files no longer listed, and prints what changed.

use std::process::ExitCode;

fn main() -> ExitCode {
    let (glsl, spirv) = vkao::shader::compile::crate_dirs();
    let modules = match vkao::shader::compile::compile_manifest(&glsl) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("vkao-shaders: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = std::fs::create_dir_all(&spirv) {
        eprintln!("vkao-shaders: cannot create {}: {e}", spirv.display());
        return ExitCode::FAILURE;
    }
    let mut wanted = std::collections::BTreeSet::new();
    for (entry, bytes) in &modules {
        let path = spirv.join(format!("{}.spv", entry.name));
        wanted.insert(path.clone());
        let old = std::fs::read(&path).ok();
        if old.as_deref() == Some(bytes.as_slice()) {
            continue;
        }
        if let Err(e) = std::fs::write(&path, bytes) {
            eprintln!("vkao-shaders: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        println!(
            "{} {}",
            if old.is_some() { "updated" } else { "created" },
            path.display()
        );
    }
    if let Ok(rd) = std::fs::read_dir(&spirv) {
        for e in rd.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "spv") && !wanted.contains(&p) {
                if let Err(err) = std::fs::remove_file(&p) {
                    eprintln!("vkao-shaders: cannot remove {}: {err}", p.display());
                    return ExitCode::FAILURE;
                }
                println!("removed {}", p.display());
            }
        }
    }
    println!(
        "{} module(s) up to date in {}",
        modules.len(),
        spirv.display()
    );
    ExitCode::SUCCESS
}
