//! Hot reload (feature `shaderc`): a changed shader in a copy of glsl/ is
//! recompiled and the technique's pipeline rebuilt between frames; a broken
//! one is reported with the compiler's message and rendering goes on with
//! the previous pipeline, all under validation.

use crate::common::*;
use ash::vk;
use std::path::Path;
use vkao::ao::Linearize;
use vkao::exec::*;
use vkao::graph::*;
use vkao::shader::HotReload;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// Linear depth of `depth` through the linearize node, read back.
fn linearize(
    gpu: &vkao::Gpu,
    lin: &Linearize,
    depth: &vkao::gpu::Image,
    camera: &vkao::ao::Camera,
) -> Vec<f32> {
    let (w, h) = (depth.desc().extent.width, depth.desc().extent.height);
    let out = vkao::gpu::Image::new(
        gpu,
        "linear",
        ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT),
        vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let mut ex = GraphExecutor::new(gpu, LaneMode::Auto).unwrap();
    let mut g = FrameGraph::new();
    let d = g.import("depth", depth, Access::ComputeSampledRead);
    let l = lin
        .add(
            &mut g,
            camera,
            d,
            vk::Format::R32_SFLOAT,
            QueueClass::Graphics,
        )
        .unwrap();
    copy_out(&mut g, l, &out);
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    bytes_f32(&out.download(Access::TransferSrc).unwrap())
}

#[test]
fn a_changed_shader_is_rebuilt_and_a_broken_one_keeps_the_old_pipeline() {
    let dir = std::env::temp_dir().join(format!("vkao-hot-reload-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&vkao::shader::compile::crate_dirs().0, &dir);
    let gpu = gpu();
    let mut reload = HotReload::new(&dir).unwrap();
    let lin = Linearize::new(&gpu).unwrap();
    let (w, h) = (24, 16);
    let camera = test_camera(w, h);
    let (hw, _) = TestScene::new(2).render(&camera, w, h);
    let depth = d32_depth(&gpu, &hw, w, h);
    let before = linearize(&gpu, &lin, &depth, &camera);
    assert!(
        reload.poll(gpu.shaders()).unwrap().is_empty(),
        "nothing changed yet"
    );

    // Twice the distance: the store line of the shader, edited on disk.
    let src = dir.join("linearize.comp");
    let text = std::fs::read_to_string(&src).unwrap();
    let store = "imageStore(linear_out, p, vec4(linear_depth));";
    assert!(
        text.contains(store),
        "linearize.comp changed shape; update this test"
    );
    std::fs::write(
        &src,
        text.replace(
            store,
            "imageStore(linear_out, p, vec4(2.0 * linear_depth));",
        ),
    )
    .unwrap();
    let events = reload.poll(gpu.shaders()).unwrap();
    let mut names: Vec<&str> = events.iter().map(|e| e.module.as_str()).collect();
    names.sort();
    assert_eq!(
        names,
        ["linearize_r16f", "linearize_r32f"],
        "only the edited source's modules recompile"
    );
    assert!(events.iter().all(|e| e.result.is_ok()), "{events:?}");
    let doubled = linearize(&gpu, &lin, &depth, &camera);
    for (a, b) in before.iter().zip(&doubled) {
        assert!(
            a.is_infinite() && b.is_infinite() || (2.0 * a - b).abs() <= 1e-5 * b.abs(),
            "{a} → {b}: the new shader did not run"
        );
    }

    // Broken: the compiler's message comes back, the doubled pipeline stays.
    std::fs::write(
        &src,
        text.replace(
            store,
            "imageStore(linear_out, p, vec4(linear_depth)) this is not glsl;",
        ),
    )
    .unwrap();
    let events = reload.poll(gpu.shaders()).unwrap();
    assert_eq!(events.len(), 2);
    for e in &events {
        let msg = e.result.as_ref().unwrap_err().to_string();
        assert!(
            msg.contains("linearize.comp") && msg.contains("error"),
            "{msg}"
        );
    }
    assert_eq!(
        linearize(&gpu, &lin, &depth, &camera),
        doubled,
        "rendering must go on with the last good pipeline"
    );

    // An include changes: every module recompiles.
    let common = dir.join("common").join("vkao.glsl");
    let inc = std::fs::read_to_string(&common).unwrap();
    std::fs::write(&common, format!("{inc}\n// touched\n")).unwrap();
    std::fs::write(&src, &text).unwrap();
    let events = reload.poll(gpu.shaders()).unwrap();
    assert_eq!(
        events.len(),
        vkao::shader::module_names().count(),
        "an include change recompiles everything"
    );
    assert!(
        events.iter().all(|e| e.result.is_ok()),
        "{:?}",
        events
            .iter()
            .filter(|e| e.result.is_err())
            .collect::<Vec<_>>()
    );
    assert_eq!(
        linearize(&gpu, &lin, &depth, &camera),
        before,
        "the restored source runs again"
    );
    assert_clean(&gpu);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_replacement_for_an_unknown_module_or_with_bad_spirv_is_refused() {
    let gpu = gpu();
    let e = gpu
        .shaders()
        .replace_module("no_such_module", vec![0; 20])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no_such_module") && e.contains("embedded modules are"),
        "{e}"
    );
    let e = gpu
        .shaders()
        .replace_module("ssao", vec![1, 2, 3])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ssao") && e.contains("replacement rejected"),
        "{e}"
    );
    assert_eq!(
        gpu.shaders().module_generation("ssao"),
        0,
        "a refused replacement changes nothing"
    );
    // Graphics stages too: a 20-byte module that is only a SPIR-V header
    // (it once passed and crashed the layer at the next draw), and a
    // vertex shader in the fragment shader's place.
    let header_only: Vec<u8> = [0x0723_0203u32, 0x0001_0000, 0, 1, 0]
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .collect();
    for (module, spirv, says) in [
        ("gbuffer_frag", header_only.clone(), "entry point"),
        ("gbuffer_vert", header_only, "entry point"),
        (
            "gbuffer_frag",
            vkao::shader::module("gbuffer_vert").unwrap().to_vec(),
            "execution model",
        ),
    ] {
        let e = gpu
            .shaders()
            .replace_module(module, spirv)
            .expect_err("a module unlike the one it replaces")
            .to_string();
        assert!(e.contains(module) && e.contains(says), "{e}");
        assert_eq!(gpu.shaders().module_generation(module), 0);
    }
    let e = HotReload::new(std::env::temp_dir())
        .unwrap_err()
        .to_string();
    assert!(e.contains("modules.txt"), "{e}");
}

/// The G-buffer pass's normals (RGBA16F, raw) of the room, as f32.
fn gbuffer_normals(gpu: &vkao::Gpu, pass: &vkao::scene::gbuffer::GBufferPass) -> Vec<f32> {
    let (w, h) = (32, 24);
    let scene = vkao::scene::builtin("room").unwrap();
    let buffers = pass.upload(&scene.mesh).unwrap();
    let depth = vkao::gpu::Image::new(
        gpu,
        "depth",
        ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
    )
    .unwrap();
    let normals = vkao::gpu::Image::new(
        gpu,
        "normals",
        ImageDesc::new_2d(w, h, vk::Format::R16G16B16A16_SFLOAT),
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let mut ex = GraphExecutor::new(gpu, LaneMode::Single).unwrap();
    let mut g = FrameGraph::new();
    let d = g.import("depth", &depth, Access::Nothing);
    let n = g.import("normals", &normals, Access::Nothing);
    let (_, n) = pass
        .add(
            &mut g,
            &buffers,
            &test_camera(w, h),
            d,
            n,
            vkao::ao::NormalSpace::View,
        )
        .unwrap();
    export_for_readback(&mut g, n);
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    normals
        .download(Access::TransferSrc)
        .unwrap()
        .chunks_exact(2)
        .map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
        .collect()
}

#[test]
fn the_gbuffer_pass_picks_up_a_reloaded_fragment_shader() {
    let dir = std::env::temp_dir().join(format!("vkao-hot-reload-gb-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&vkao::shader::compile::crate_dirs().0, &dir);
    let gpu = gpu();
    let mut reload = HotReload::new(&dir).unwrap();
    let pass = vkao::scene::gbuffer::GBufferPass::new(&gpu).unwrap();
    let before = gbuffer_normals(&gpu, &pass);
    assert!(before.iter().any(|&v| v.abs() > 0.5), "no normals drawn");
    let src = dir.join("gbuffer.frag");
    let text = std::fs::read_to_string(&src).unwrap();
    let raw = "out_normal = vec4(n, 0.0);";
    assert!(
        text.contains(raw),
        "gbuffer.frag changed shape; update this test"
    );
    std::fs::write(&src, text.replace(raw, "out_normal = vec4(-n, 0.0);")).unwrap();
    let events = reload.poll(gpu.shaders()).unwrap();
    assert_eq!(events.len(), 1, "{events:?}");
    assert!(
        events[0].module == "gbuffer_frag" && events[0].result.is_ok(),
        "{events:?}"
    );
    let after = gbuffer_normals(&gpu, &pass);
    for (i, (a, b)) in before.iter().zip(&after).enumerate() {
        if i % 4 < 3 {
            assert_eq!(
                *a, -*b,
                "texel component {i}: the reloaded shader did not run"
            );
        }
    }
    assert_clean(&gpu);
    let _ = std::fs::remove_dir_all(&dir);
}
