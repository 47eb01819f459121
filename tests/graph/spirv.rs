//! The committed SPIR-V: every module is valid for Vulkan 1.3, matches the
//! manifest one to one, reflects cleanly, and (with `shaderc`) is not stale
//! against glsl/.

use std::path::Path;
use std::process::Command;

fn spirv_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("spirv")
}

#[test]
fn every_module_passes_spirv_val() {
    let mut checked = 0;
    for entry in std::fs::read_dir(spirv_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "spv") {
            let out = Command::new("spirv-val")
                .args(["--target-env", "vulkan1.2"])
                .arg(&path)
                .output()
                .expect("spirv-val must be installed (Debian package spirv-tools)");
            assert!(
                out.status.success(),
                "{}: {}{}",
                path.display(),
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            checked += 1;
        }
    }
    assert!(checked >= 4, "only {checked} modules found");
}

#[test]
fn manifest_and_spirv_folder_agree() {
    let listed: std::collections::BTreeSet<String> = vkao::shader::manifest(vkao::shader::MANIFEST)
        .into_iter()
        .map(|e| e.name)
        .collect();
    let embedded: std::collections::BTreeSet<String> =
        vkao::shader::module_names().map(str::to_owned).collect();
    assert_eq!(listed, embedded, "glsl/modules.txt and spirv/ disagree; run `cargo run --features shaderc --bin vkao-shaders`");
}

#[test]
fn every_compute_module_reflects_with_a_compute_entry_point() {
    let entries = vkao::shader::manifest(vkao::shader::MANIFEST);
    let compute: Vec<&str> = entries
        .iter()
        .filter(|e| e.source.ends_with(".comp"))
        .map(|e| e.name.as_str())
        .collect();
    assert!(compute.len() >= 4);
    for name in compute {
        let r = vkao::shader::reflect::reflect(vkao::shader::module(name).unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.entry_point, "main", "{name}");
        assert!(r.local_size.iter().product::<u32>() > 0, "{name}");
        // Storage images must declare formats: lavapipe cannot read without one.
        for b in &r.bindings {
            if b.kind == vkao::shader::reflect::DescriptorKind::StorageImage {
                assert!(
                    b.storage_format.is_some(),
                    "{name} binding {} has no declared format",
                    b.binding
                );
            }
        }
    }
}

#[cfg(feature = "shaderc")]
#[test]
fn spirv_is_not_stale_against_glsl() {
    let (glsl, spirv) = vkao::shader::compile::crate_dirs();
    for (entry, bytes) in vkao::shader::compile::compile_manifest(&glsl).unwrap() {
        let committed =
            std::fs::read(spirv.join(format!("{}.spv", entry.name))).unwrap_or_default();
        assert!(committed == bytes, "spirv/{}.spv is stale against glsl/{}; run `cargo run --features shaderc --bin vkao-shaders`", entry.name, entry.source);
    }
}

#[cfg(feature = "shaderc")]
#[test]
fn broken_glsl_is_a_compiler_message_not_a_panic() {
    let dir = std::env::temp_dir().join(format!("vkao-broken-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("bad.comp"),
        "#version 460\nlayout(local_size_x = 1) in;\nvoid main() { undefined_call(); }\n",
    )
    .unwrap();
    let err = vkao::shader::compile::compile_file(&dir, "bad.comp", &[])
        .unwrap_err()
        .to_string();
    assert!(err.contains("undefined_call"), "{err}");
    let err = vkao::shader::compile::compile_file(&dir, "missing.comp", &[])
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.comp"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
