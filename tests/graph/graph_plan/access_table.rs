//! The access table against the spec, row by row, and transient usage.

use super::*;

/// One row of the spec: what an access means in Vulkan sync2 terms.
pub(super) struct Row {
    pub(super) stage: S,
    pub(super) access: A,
    pub(super) layout: L,
    pub(super) image_usage: U,
    pub(super) buffer_usage: B,
    pub(super) writes: bool,
    pub(super) reads: bool,
    pub(super) for_images: bool,
    pub(super) for_buffers: bool,
    pub(super) graphics_queue: bool,
}

/// The spec, written out independently of `Access::info`. The match is
/// exhaustive so a new access cannot be added without a row.
#[rustfmt::skip]
pub(super) fn expected(a: Access) -> Row {
    let row = |stage, access, layout, image_usage, buffer_usage, writes, reads, for_images, for_buffers, graphics_queue| Row {
        stage, access, layout, image_usage, buffer_usage, writes, reads, for_images, for_buffers, graphics_queue,
    };
    let (t, f) = (true, false);
    match a {
        Access::Nothing => row(S::NONE, A::NONE, L::UNDEFINED, U::empty(), B::empty(), f, f, t, t, f),
        Access::ComputeSampledRead => row(S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL, U::SAMPLED, B::empty(), f, t, t, f, f),
        Access::ComputeStorageRead => row(S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, L::GENERAL, U::STORAGE, B::STORAGE_BUFFER, f, t, t, t, f),
        Access::ComputeStorageWrite => row(S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL, U::STORAGE, B::STORAGE_BUFFER, t, f, t, t, f),
        Access::ComputeStorageReadWrite => row(S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, L::GENERAL, U::STORAGE, B::STORAGE_BUFFER, t, t, t, t, f),
        Access::ComputeUniformRead => row(S::COMPUTE_SHADER, A::UNIFORM_READ, L::UNDEFINED, U::empty(), B::UNIFORM_BUFFER, f, t, f, t, f),
        Access::VertexUniformRead => row(S::VERTEX_SHADER, A::UNIFORM_READ, L::UNDEFINED, U::empty(), B::UNIFORM_BUFFER, f, t, f, t, t),
        Access::FragmentSampledRead => row(S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL, U::SAMPLED, B::empty(), f, t, t, f, t),
        Access::FragmentUniformRead => row(S::FRAGMENT_SHADER, A::UNIFORM_READ, L::UNDEFINED, U::empty(), B::UNIFORM_BUFFER, f, t, f, t, t),
        Access::VertexBufferRead => row(S::VERTEX_ATTRIBUTE_INPUT, A::VERTEX_ATTRIBUTE_READ, L::UNDEFINED, U::empty(), B::VERTEX_BUFFER, f, t, f, t, t),
        Access::IndexBufferRead => row(S::INDEX_INPUT, A::INDEX_READ, L::UNDEFINED, U::empty(), B::INDEX_BUFFER, f, t, f, t, t),
        Access::ColorAttachmentWrite => row(S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE, L::COLOR_ATTACHMENT_OPTIMAL, U::COLOR_ATTACHMENT, B::empty(), t, t, t, f, t),
        Access::DepthAttachmentWrite => row(S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS, A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE, L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL, U::DEPTH_STENCIL_ATTACHMENT, B::empty(), t, t, t, f, t),
        Access::DepthAttachmentRead => row(S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS, A::DEPTH_STENCIL_ATTACHMENT_READ, L::DEPTH_STENCIL_READ_ONLY_OPTIMAL, U::DEPTH_STENCIL_ATTACHMENT, B::empty(), f, t, t, f, t),
        Access::TransferSrc => row(S::COPY | S::BLIT | S::CLEAR, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL, U::TRANSFER_SRC, B::TRANSFER_SRC, f, t, t, t, f),
        Access::TransferDst => row(S::COPY | S::BLIT | S::CLEAR, A::TRANSFER_WRITE, L::TRANSFER_DST_OPTIMAL, U::TRANSFER_DST, B::TRANSFER_DST, t, f, t, t, f),
        Access::HostRead => row(S::HOST, A::HOST_READ, L::GENERAL, U::empty(), B::empty(), f, t, t, t, f),
        Access::HostWrite => row(S::HOST, A::HOST_WRITE, L::GENERAL, U::empty(), B::empty(), t, f, t, t, f),
        // All stages, so the first barrier after an acquire chains with
        // the acquire semaphore's wait whatever stage it names.
        Access::Present => row(S::ALL_COMMANDS, A::NONE, L::PRESENT_SRC_KHR, U::empty(), B::empty(), f, t, t, f, f),
        Access::General => row(S::ALL_COMMANDS, A::MEMORY_READ | A::MEMORY_WRITE, L::GENERAL, U::empty(), B::empty(), t, t, t, t, f),
    }
}

#[test]
fn access_table_matches_the_spec_for_every_access() {
    let mut seen = std::collections::BTreeSet::new();
    for a in Access::ALL {
        assert!(seen.insert(a), "{a:?} is listed twice in Access::ALL");
        let want = expected(a);
        let got = a.info();
        assert_eq!(got.stage, want.stage, "{a:?} stage");
        assert_eq!(got.access, want.access, "{a:?} access mask");
        assert_eq!(got.layout, want.layout, "{a:?} layout");
        assert_eq!(got.image_usage, want.image_usage, "{a:?} image usage");
        assert_eq!(got.buffer_usage, want.buffer_usage, "{a:?} buffer usage");
        assert_eq!(got.writes, want.writes, "{a:?} writes");
        assert_eq!(got.reads, want.reads, "{a:?} reads");
        assert_eq!(got.for_images, want.for_images, "{a:?} for images");
        assert_eq!(got.for_buffers, want.for_buffers, "{a:?} for buffers");
        assert_eq!(a.writes(), want.writes, "{a:?} writes()");
        assert_eq!(
            a.needs_storage(),
            want.image_usage.contains(U::STORAGE),
            "{a:?} needs_storage()"
        );
        assert_eq!(
            a.needs_graphics_queue(),
            want.graphics_queue,
            "{a:?} needs_graphics_queue()"
        );
        // Sync2 consistency: an access mask never comes without a stage.
        if !got.access.is_empty() {
            assert_ne!(got.stage, S::NONE, "{a:?} has accesses but no stage");
        }
    }
    assert_eq!(seen.len(), 20, "Access::ALL misses a variant");
}

#[test]
fn transient_usage_is_the_union_of_its_declared_accesses() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let untouched = g.create_image("untouched", desc(1));
    let t = write_pass(&mut g, "write", GFX, t, Access::ComputeStorageWrite);
    read_pass(&mut g, "sample", GFX, t, Access::ComputeSampledRead);
    read_pass(&mut g, "copy", GFX, t, Access::TransferSrc);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    match transient(&plan, t) {
        Transient::Image { usage, desc: d, .. } => {
            assert_eq!(*usage, U::STORAGE | U::SAMPLED | U::TRANSFER_SRC);
            assert_eq!(*d, desc(1));
        }
        other => panic!("expected an image transient, got {other:?}"),
    }
    assert!(
        plan.transients
            .iter()
            .all(|x| x.resource() != untouched.index()),
        "an unused transient needs no memory"
    );
}
