//! The generated `shader::interface` against what it was generated from:
//! each module's reflection (read again here, at run time) and
//! glsl/modules.txt. No device needed.

use vkao::shader::interface::{self, OutputFormat};
use vkao::shader::reflect::{self, DescriptorKind, Reflection, SpecValue};
use vkao::shader::Module;

fn reflection(m: Module) -> Reflection {
    reflect::reflect_any_stage(m.spirv()).unwrap_or_else(|e| panic!("{}: {e}", m.name()))
}

/// Modules the manifest lists for this build: the harness ones only with
/// the feature.
fn listed() -> Vec<vkao::shader::ManifestEntry> {
    vkao::shader::manifest(vkao::shader::MANIFEST)
        .into_iter()
        .filter(|e| cfg!(feature = "harness") || !e.harness)
        .collect()
}

#[test]
fn modules_follow_the_manifest() {
    let entries = listed();
    let names: Vec<&str> = Module::ALL.iter().map(|m| m.name()).collect();
    let expected: Vec<&str> = entries.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, expected);
    for (m, e) in Module::ALL.iter().zip(&entries) {
        assert_eq!(Module::from_name(&e.name), Some(*m));
        assert_eq!(m.source(), e.source, "{}", e.name);
        let defines: Vec<(String, String)> = m
            .defines()
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        assert_eq!(defines, e.defines, "{}", e.name);
        assert_eq!(
            m.spirv(),
            vkao::shader::module(&e.name).unwrap(),
            "{}",
            e.name
        );
    }
    assert_eq!(Module::from_name("no_such_module"), None);
    assert_eq!(Module::Ssao.name(), "ssao");
    assert_eq!(Module::LinearizeR32f.name(), "linearize_r32f");
    // One interface per source, listing the modules compiled from it.
    assert!(interface::gtao_denoise::MODULES.contains(&Module::GtaoDenoiseAlpha));
    for &m in Module::ALL {
        let modules = m.siblings();
        assert!(
            modules.contains(&m),
            "{}: not in its source's MODULES",
            m.name()
        );
        assert!(
            modules.iter().all(|o| o.source() == m.source()),
            "{}",
            m.name()
        );
    }
}

#[test]
fn embedded_modules_are_the_listed_ones() {
    let embedded: std::collections::BTreeSet<&str> = vkao::shader::module_names().collect();
    let listed: Vec<_> = listed();
    let listed: std::collections::BTreeSet<&str> = listed.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(embedded, listed);
    if !cfg!(feature = "harness") {
        let err = vkao::shader::module("test_affine").unwrap_err().to_string();
        assert!(err.contains("harness"), "{err}");
    }
}

#[test]
fn tables_agree_with_reflection() {
    for &m in Module::ALL {
        let name = m.name();
        let r = reflection(m);
        if m.source().ends_with(".comp") {
            assert_eq!(reflect::reflect(m.spirv()).as_ref(), Ok(&r), "{name}");
        }

        assert!(r.bindings.iter().all(|b| b.set == 0), "{name}: set 0 only");
        let bindings: Vec<u32> = m.bindings().iter().map(|&(_, b)| b).collect();
        let reflected: Vec<u32> = r.bindings.iter().map(|b| b.binding).collect();
        assert_eq!(bindings, reflected, "{name} bindings");
        assert!(m.bindings().iter().all(|(n, _)| !n.is_empty()), "{name}");

        let ids: Vec<u32> = m.spec_ids().iter().map(|&(_, id)| id).collect();
        let reflected: Vec<u32> = r.spec_constants.iter().map(|s| s.id).collect();
        assert_eq!(ids, reflected, "{name} spec ids");

        assert_eq!(m.push_size(), r.push_constant_size as usize, "{name}");
        let fields = m.push_fields();
        if r.push_constant_size == 0 {
            assert!(fields.is_empty(), "{name}");
            continue;
        }
        // Fields tile the range without gaps (padding is explicit) ...
        let mut end = 0;
        for &(field, offset, size) in fields {
            assert_eq!(offset, end, "{name}.{field} leaves a gap or overlaps");
            end = offset + size;
        }
        assert_eq!(end, m.push_size(), "{name}");
        // ... and the named ones sit where the SPIR-V reads its members.
        let named: Vec<(usize, usize)> = fields
            .iter()
            .filter(|(f, _, _)| !f.starts_with("_pad"))
            .map(|&(_, o, s)| (o, s))
            .collect();
        let members: Vec<(usize, usize)> = r
            .push_constants
            .iter()
            .map(|p| (p.offset as usize, p.size as usize))
            .collect();
        assert_eq!(named, members, "{name} push members");
    }
}

#[test]
fn output_variants_are_found_within_their_family() {
    use OutputFormat::{Alpha, R16f, R8};
    let family = |m: Module| [R8, R16f, Alpha].map(|f| m.with_output(f));
    let blur = [
        Some(Module::BlurR8),
        Some(Module::BlurR16f),
        Some(Module::BlurAlpha),
    ];
    for m in [
        Module::BlurPacked,
        Module::BlurR8,
        Module::BlurR16f,
        Module::BlurAlpha,
    ] {
        assert_eq!(family(m), blur, "{m:?}");
    }
    let denoise = [
        Some(Module::GtaoDenoiseR8),
        Some(Module::GtaoDenoiseR16f),
        Some(Module::GtaoDenoiseAlpha),
    ];
    assert_eq!(family(Module::GtaoDenoise), denoise);
    assert_eq!(family(Module::GtaoDenoiseR16f), denoise);
    let apply = [
        Some(Module::CacaoApplyR8),
        Some(Module::CacaoApplyR16f),
        Some(Module::CacaoApplyAlpha),
    ];
    assert_eq!(family(Module::CacaoApplyR8), apply);
    assert_eq!(family(Module::CacaoApplyAlpha), apply);
    let hbao_blur = [
        Some(Module::HbaoBlurR8),
        Some(Module::HbaoBlurR16f),
        Some(Module::HbaoBlurAlpha),
    ];
    assert_eq!(family(Module::HbaoBlurR8), hbao_blur);
    // The layered blur's distances come from other defines: its own family.
    let hbao_blur_layers = [
        Some(Module::HbaoBlurLayersR8),
        Some(Module::HbaoBlurLayersR16f),
        Some(Module::HbaoBlurLayersAlpha),
    ];
    assert_eq!(family(Module::HbaoBlurLayers), hbao_blur_layers);
    assert_eq!(family(Module::HbaoBlurLayersAlpha), hbao_blur_layers);
    let upsample = [
        Some(Module::CacaoUpsampleR8),
        Some(Module::CacaoUpsampleR16f),
        Some(Module::CacaoUpsampleAlpha),
    ];
    assert_eq!(family(Module::CacaoUpsampleR16f), upsample);
    // No output variants, and other defines keep families apart.
    for m in [
        Module::Ssao,
        Module::SsaoNormals,
        Module::Gtao,
        Module::LinearizeR32f,
        Module::CacaoInterleave,
        Module::CacaoInterleaveR8,
        // The x blur reads packed (occlusion, distance) texels and only
        // ever writes occlusion for the y blur.
        Module::HbaoBlur,
    ] {
        assert_eq!(family(m), [None; 3], "{m:?}");
    }
    // Every answer is a module of the same source that writes that format.
    for &m in Module::ALL {
        for (f, define) in [(R8, "OUT_R8"), (R16f, "OUT_R16F"), (Alpha, "OUT_ALPHA")] {
            if let Some(t) = m.with_output(f) {
                assert_eq!(t.source(), m.source());
                assert!(t.defines().contains(&(define, "1")), "{m:?} -> {t:?}");
            }
        }
    }
}

#[test]
fn ssao_interface_matches_its_reflection() {
    use interface::ssao;
    let r = reflection(Module::Ssao);
    let kind = |binding: u32| {
        r.bindings
            .iter()
            .find(|b| b.binding == binding)
            .map(|b| b.kind)
    };
    assert_eq!(ssao::binding::DEPTH_TEX, 0);
    assert_eq!(ssao::binding::NOISE_TEX, 1);
    assert_eq!(ssao::binding::AO_OUT, 3);
    assert_eq!(
        kind(ssao::binding::DEPTH_TEX),
        Some(DescriptorKind::CombinedImageSampler)
    );
    assert_eq!(
        kind(ssao::binding::AO_OUT),
        Some(DescriptorKind::StorageImage)
    );
    // Only the variant with a normal input has the binding.
    assert_eq!(kind(2), None);
    assert_eq!(interface::ssao::binding::NORMAL_TEX, 2);

    let default = |id: u32| {
        r.spec_constants
            .iter()
            .find(|s| s.id == id)
            .map(|s| s.default)
    };
    // The GLSL declares `const int SAMPLE_COUNT = 8`, `bool BLUE_NOISE = true`.
    assert_eq!(default(ssao::spec::SAMPLE_COUNT), Some(SpecValue::I32(8)));
    assert_eq!(default(ssao::spec::BLUE_NOISE), Some(SpecValue::Bool(true)));
    assert_eq!(ssao::spec::NORMAL_MODE, 1);

    // vec3 camera_x, float inv_width, ... ivec2 noise_offset at 96, then
    // contrast, sky_depth, forward: one named member per meaning.
    assert_eq!(ssao::Push::SIZE, 116);
    assert_eq!(ssao::Push::SIZE, r.push_constant_size as usize);
    assert_eq!(std::mem::size_of::<ssao::Push>(), 116);
    let push = ssao::Push {
        camera_x: [1.0, 2.0, 3.0],
        inv_width: 4.0,
        noise_offset: [7, -2],
        contrast: 0.5,
        forward: -1.0,
        ..Default::default()
    };
    let bytes = push.as_bytes();
    assert_eq!(bytes.len(), 116);
    let float = |at: usize| f32::from_ne_bytes(bytes[at..at + 4].try_into().unwrap());
    let int = |at: usize| i32::from_ne_bytes(bytes[at..at + 4].try_into().unwrap());
    assert_eq!([float(0), float(8), float(12)], [1.0, 3.0, 4.0]);
    assert_eq!([int(96), int(100)], [7, -2]);
    assert_eq!([float(104), float(112)], [0.5, -1.0]);
    assert_eq!(float(48), 0.0);
}

#[test]
fn mixed_push_blocks_keep_glsl_types_and_offsets() {
    use interface::{cacao_prepare, gbuffer_vert, linearize};
    // vec4 inv_row_z, inv_row_w; vec2 inv_size; float forward, sky_depth.
    let p = linearize::Push {
        inv_size: [0.5, 0.25],
        sky_depth: 1.0,
        ..Default::default()
    };
    let b = p.as_bytes();
    assert_eq!(b.len(), 48);
    assert_eq!(&b[32..36], &0.5f32.to_ne_bytes());
    assert_eq!(&b[44..48], &1.0f32.to_ne_bytes());
    // ... int layer_step, int stride after them.
    let p = cacao_prepare::Push {
        layer_step: 3,
        stride: -2,
        ..Default::default()
    };
    let b = p.as_bytes();
    assert_eq!(b.len(), 56);
    assert_eq!(&b[48..52], &3i32.to_ne_bytes());
    assert_eq!(&b[52..56], &(-2i32).to_ne_bytes());
    // A vertex shader's mat4s, column by column.
    let mut p = gbuffer_vert::Push::default();
    p.view[3][2] = 7.0;
    assert_eq!(&p.as_bytes()[64 + 56..64 + 60], &7.0f32.to_ne_bytes());
    assert_eq!(gbuffer_vert::Push::SIZE, 128);
}

/// A source's interface holds every variant's bindings, each marked with
/// the variants that have it; the numbers are those of that variant's own
/// `#ifdef` branch.
#[test]
fn variant_specific_bindings_come_from_their_own_branch() {
    use interface::{cacao_importance_blur, cacao_ssao, gtao, hbao};
    let storage_buffer = |m: Module, binding: u32| {
        reflection(m)
            .bindings
            .iter()
            .any(|b| b.binding == binding && b.kind == DescriptorKind::StorageBuffer)
    };
    // The anonymous `buffer LoadCounter { uint load_sum; }` block is named
    // after its block name.
    assert_eq!(cacao_importance_blur::binding::LOAD_COUNTER, 2);
    assert!(storage_buffer(
        Module::CacaoImportanceB,
        cacao_importance_blur::binding::LOAD_COUNTER
    ));
    assert!(!storage_buffer(
        Module::CacaoImportanceA,
        cacao_importance_blur::binding::LOAD_COUNTER
    ));
    assert_eq!(gtao::binding::LOAD_COUNTER, 8);
    assert!(storage_buffer(
        Module::GtaoAdaptive,
        gtao::binding::LOAD_COUNTER
    ));
    assert_eq!(gtao::binding::IMPORTANCE_TEX, 7);
    assert_eq!(cacao_ssao::binding::TAPS_OUT, 7);
    assert_eq!(hbao::binding::LAYERS, 1);
    assert_eq!(hbao::binding::AO_OUT, 3);
    let layered = reflection(Module::HbaoLayered);
    let ao_out = layered.bindings.iter().find(|b| b.binding == 3).unwrap();
    assert!(ao_out.arrayed, "the LAYERED branch's image2DArray");
}

/// The checked-in interface (src/shader/generated/) is what the generator
/// makes of spirv/ and glsl/ now: a shader changed without regenerating
/// fails here, naming the file. `VKAO_UPDATE_GENERATED=1` rewrites them.
#[test]
fn generated_interface_is_fresh() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os("VKAO_UPDATE_GENERATED").is_some() {
        vkao::shader::codegen::write_generated(root).expect("regenerate");
    }
    let generated = vkao::shader::codegen::generate(root).expect("generate");
    for (name, text) in &generated.files {
        let path = root.join(vkao::shader::codegen::GENERATED_DIR).join(name);
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == *text,
            "{} is stale: regenerate it with `cargo run --features shaderc --bin vkao-shaders` \
             (or VKAO_UPDATE_GENERATED=1 cargo test --features harness --test graph generated_interface)",
            path.display()
        );
    }
}
