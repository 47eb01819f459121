//! `compile` checks every declared dispatch against its module's
//! reflection, with no device: a wrong slot, kind, format, push size or a
//! binding declared too late is a `GraphError::Binding` naming the pass.

use ash::vk;
use std::sync::Arc;
use vkao::graph::*;
use vkao::shader::interface::blur;
use vkao::shader::reflect::{reflect, Reflection};
use vkao::shader::Module;

/// A module's interface without a pipeline: enough for `compile`.
struct Interface {
    module: Module,
    reflection: Reflection,
}

impl ComputeShader for Interface {
    fn name(&self) -> &str {
        self.module.name()
    }
    fn specialization(&self) -> &str {
        ""
    }
    fn reflection(&self) -> &Reflection {
        &self.reflection
    }
    fn pipeline(&self) -> vk::Pipeline {
        vk::Pipeline::null()
    }
    fn layout(&self) -> vk::PipelineLayout {
        vk::PipelineLayout::null()
    }
    fn set_layouts(&self) -> &[vk::DescriptorSetLayout] {
        &[]
    }
}

fn blur() -> Arc<Interface> {
    Arc::new(Interface {
        module: Module::BlurR8,
        reflection: reflect(Module::BlurR8.spirv()).unwrap(),
    })
}

fn compile(g: &FrameGraph<'_>) -> vkao::Result<Plan> {
    let one = QueueSetup {
        graphics_family: 0,
        compute_family: None,
    };
    g.compile(&one, LaneMode::Single)
}

/// The blur's source and an output of `format`, as a pass declares them.
fn graph(format: vk::Format) -> (FrameGraph<'static>, ImageHandle, ImageHandle) {
    let mut g = FrameGraph::new();
    let src = g.import_image(
        "src",
        ImportedImage {
            image: vk::Image::null(),
            desc: ImageDesc::new_2d(16, 8, vk::Format::R8G8B8A8_UNORM),
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::STORAGE,
            current: Access::ComputeStorageWrite,
            queue_family: 0,
        },
    );
    let dst = g.import_image(
        "dst",
        ImportedImage {
            image: vk::Image::null(),
            desc: ImageDesc::new_2d(16, 8, format),
            usage: vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED,
            current: Access::Nothing,
            queue_family: 0,
        },
    );
    (g, src, dst)
}

fn binding_error(g: &FrameGraph<'_>) -> String {
    match compile(g) {
        Err(vkao::Error::Graph(e @ vkao::GraphError::Binding { .. })) => e.to_string(),
        other => panic!("expected a binding error, got {other:?}"),
    }
}

#[test]
fn a_dispatch_that_matches_its_reflection_compiles() {
    let (mut g, src, dst) = graph(vk::Format::R8_UNORM);
    let mut p = g.add_pass("blur", QueueClass::Graphics);
    p.sampled_linear(blur::binding::SRC, src);
    let out = p.storage(blur::binding::DST, dst);
    p.dispatch(&blur(), &[], [2, 1, 1]);
    g.export_image(
        out,
        ExportState {
            access: Access::ComputeSampledRead,
            queue_family: None,
        },
    );
    compile(&g).unwrap();
}

#[test]
fn a_missing_binding_is_refused() {
    let (mut g, src, _) = graph(vk::Format::R8_UNORM);
    let mut p = g.add_pass("blur", QueueClass::Graphics);
    p.sampled_linear(blur::binding::SRC, src);
    p.dispatch(&blur(), &[], [2, 1, 1]);
    let e = binding_error(&g);
    assert!(
        e.contains("'blur'") && e.contains("was not given a resource"),
        "{e}"
    );
}

#[test]
fn a_slot_the_module_lacks_or_of_the_wrong_kind_is_refused() {
    let (mut g, src, dst) = graph(vk::Format::R8_UNORM);
    let mut p = g.add_pass("blur", QueueClass::Graphics);
    p.sampled_linear(7, src);
    let _ = p.storage(blur::binding::DST, dst);
    p.dispatch(&blur(), &[], [2, 1, 1]);
    assert!(binding_error(&g).contains("no binding 7"));

    let (mut g, src, dst) = graph(vk::Format::R8_UNORM);
    let mut p = g.add_pass("blur", QueueClass::Graphics);
    // The source where the output goes, and the reverse.
    let _ = p.storage(blur::binding::SRC, dst);
    p.sampled(blur::binding::DST, src);
    p.dispatch(&blur(), &[], [2, 1, 1]);
    let e = binding_error(&g);
    assert!(
        e.contains("but a storage image was given") || e.contains("but a sampled image was given"),
        "{e}"
    );
}

#[test]
fn a_storage_image_of_another_format_is_refused() {
    let (mut g, src, dst) = graph(vk::Format::R16_SFLOAT);
    let mut p = g.add_pass("blur", QueueClass::Graphics);
    p.sampled_linear(blur::binding::SRC, src);
    let _ = p.storage(blur::binding::DST, dst);
    p.dispatch(&blur(), &[], [2, 1, 1]);
    let e = binding_error(&g);
    assert!(e.contains("R8_UNORM") && e.contains("R16_SFLOAT"), "{e}");
}

#[test]
fn push_constants_of_the_wrong_size_are_refused() {
    let (mut g, src, dst) = graph(vk::Format::R8_UNORM);
    let mut p = g.add_pass("blur", QueueClass::Graphics);
    p.sampled_linear(blur::binding::SRC, src);
    let _ = p.storage(blur::binding::DST, dst);
    p.dispatch(&blur(), &[0; 16], [2, 1, 1]);
    let e = binding_error(&g);
    assert!(e.contains("0 bytes of push constants, 16 given"), "{e}");
}

/// A typed push block is its source's: handing one module another
/// source's `Push` is refused by name, even where the sizes would match.
#[test]
fn another_sources_push_block_is_refused() {
    let hbao_blur = Arc::new(Interface {
        module: Module::HbaoBlurR8,
        reflection: reflect(Module::HbaoBlurR8.spirv()).unwrap(),
    });
    // cacao_blur's block is one float, like hbao_blur's.
    let other = vkao::shader::interface::cacao_blur::Push { sharpness: 1.0 };
    let own = vkao::shader::interface::hbao_blur::Push { sharpness: 1.0 };
    assert_eq!(other.as_bytes().len(), own.as_bytes().len());
    let build = |push: &dyn Fn(&mut vkao::graph::PassBuilder<'_, '_>)| {
        let (mut g, src, dst) = graph(vk::Format::R8_UNORM);
        let mut p = g.add_pass("blur", QueueClass::Graphics);
        p.sampled(vkao::shader::interface::hbao_blur::binding::AO_IN, src);
        let _ = p.storage(vkao::shader::interface::hbao_blur::binding::DST, dst);
        push(&mut p);
        compile(&g)
    };
    let e = build(&|p| {
        p.dispatch(&hbao_blur, &other, [2, 1, 1]);
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("glsl/cacao_blur.comp's block") && e.contains("glsl/hbao_blur.comp"),
        "{e}"
    );
    let ok = build(&|p| {
        p.dispatch(&hbao_blur, &own, [2, 1, 1]);
    });
    assert!(
        !ok.as_ref().is_err_and(|e| e.to_string().contains("block")),
        "{ok:?}"
    );
}

#[test]
fn a_binding_declared_after_dispatch_is_refused() {
    let (mut g, src, dst) = graph(vk::Format::R8_UNORM);
    let mut p = g.add_pass("blur", QueueClass::Graphics);
    p.sampled_linear(blur::binding::SRC, src);
    p.dispatch(&blur(), &[], [2, 1, 1]);
    let _ = p.storage(blur::binding::DST, dst);
    let e = binding_error(&g);
    assert!(e.contains("declared after dispatch()"), "{e}");
}

#[test]
fn a_pass_given_its_commands_twice_is_refused() {
    let (mut g, src, dst) = graph(vk::Format::R8_UNORM);
    let mut p = g.add_pass("blur", QueueClass::Graphics);
    p.sampled_linear(blur::binding::SRC, src);
    let _ = p.storage(blur::binding::DST, dst);
    p.dispatch(&blur(), &[], [2, 1, 1]);
    // A second set of commands would replace the dispatch `compile` checked.
    p.record(|_| Ok(()));
    match compile(&g) {
        Err(vkao::Error::Graph(vkao::GraphError::RecordedTwice { pass })) => {
            assert_eq!(pass, "blur")
        }
        other => panic!("expected RecordedTwice, got {other:?}"),
    }
}
