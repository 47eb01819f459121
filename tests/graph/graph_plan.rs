//! Device-free tests of the frame graph: the access table, compiled plans
//! (barriers, lanes, semaphores, ownership transfers, transients), the
//! errors `compile` reports, and a property test that replays random graphs
//! through the independent checker. Plans are plain data, so none of this
//! needs a Vulkan device; imported handles are `vk::Image::null()`.

use ash::vk;
use proptest::prelude::*;
use vkao::graph::{
    check_plan, Access, Barrier, BarrierTarget, BufferDesc, BufferHandle, ExportState, FindingKind,
    FrameGraph, ImageDesc, ImageHandle, ImportedBuffer, ImportedImage, LaneMode, Plan, QueueClass,
    QueueSetup, Subresources, Transient,
};
use vkao::GraphError;

type S = vk::PipelineStageFlags2;
type A = vk::AccessFlags2;
type L = vk::ImageLayout;
type U = vk::ImageUsageFlags;
type B = vk::BufferUsageFlags;

const ONE_FAMILY: QueueSetup = QueueSetup {
    graphics_family: 0,
    compute_family: None,
};
const TWO_FAMILIES: QueueSetup = QueueSetup {
    graphics_family: 0,
    compute_family: Some(1),
};
const MODES: [LaneMode; 3] = [LaneMode::Single, LaneMode::Auto, LaneMode::Split];
const IGNORED: u32 = vk::QUEUE_FAMILY_IGNORED;
/// A colour format that is also a storage format.
const COLOR: vk::Format = vk::Format::R16_SFLOAT;
const GFX: QueueClass = QueueClass::Graphics;
const ASYNC: QueueClass = QueueClass::AsyncCompute;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

fn desc(mips: u32) -> ImageDesc {
    ImageDesc::new_2d(64, 64, COLOR).with_mips(mips)
}

fn depth_desc() -> ImageDesc {
    ImageDesc::new_2d(64, 64, vk::Format::D32_SFLOAT)
}

fn every_usage() -> U {
    U::SAMPLED | U::STORAGE | U::TRANSFER_SRC | U::TRANSFER_DST | U::COLOR_ATTACHMENT
}

fn imported(desc: ImageDesc, usage: U, current: Access, queue_family: u32) -> ImportedImage {
    ImportedImage {
        image: vk::Image::null(),
        desc,
        usage,
        current,
        queue_family,
    }
}

/// A pass that writes (all of) one image; returns the new version.
fn write_pass(
    g: &mut FrameGraph<'_>,
    name: &str,
    queue: QueueClass,
    image: ImageHandle,
    access: Access,
) -> ImageHandle {
    g.add_pass(name, queue).write(image, access)
}

/// A pass that reads (all of) one image.
fn read_pass(
    g: &mut FrameGraph<'_>,
    name: &str,
    queue: QueueClass,
    image: ImageHandle,
    access: Access,
) {
    g.add_pass(name, queue).read(image, access);
}

/// Compiles and insists that the independent checker accepts the plan.
fn compile(g: &FrameGraph<'_>, queues: QueueSetup, mode: LaneMode) -> Plan {
    let plan = g
        .compile(&queues, mode)
        .unwrap_or_else(|e| panic!("compile ({mode:?}, {queues:?}) failed: {e}"));
    let problems = check_plan(g, &plan);
    assert!(
        problems.is_empty(),
        "check_plan ({mode:?}) found problems:\n{}\n{plan}",
        problems
            .iter()
            .map(|p| p.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    );
    plan
}

/// The graph error `compile` reports (wrapped in `vkao::Error::Graph`).
fn graph_error(g: &FrameGraph<'_>) -> GraphError {
    match g.compile(&ONE_FAMILY, LaneMode::Single) {
        Err(vkao::Error::Graph(e)) => e,
        Err(other) => panic!("expected vkao::Error::Graph, got {other:?}"),
        Ok(plan) => panic!("expected a graph error, got a plan:\n{plan}"),
    }
}

fn pass_barriers<'p>(plan: &'p Plan, pass: &str) -> &'p [Barrier] {
    &plan
        .pass(pass)
        .unwrap_or_else(|| panic!("no pass '{pass}' in\n{plan}"))
        .barriers
}

fn pass_index(plan: &Plan, pass: &str) -> usize {
    plan.passes
        .iter()
        .position(|p| p.name == pass)
        .unwrap_or_else(|| panic!("no pass '{pass}'"))
}

fn submission_of(plan: &Plan, pass: &str) -> usize {
    plan.submission_of(pass_index(plan, pass))
        .unwrap_or_else(|| panic!("pass '{pass}' is in no submission"))
}

/// Every barrier with the submission that records it, in recording order.
fn barriers_in_order(plan: &Plan) -> Vec<(usize, &Barrier)> {
    let mut out = Vec::new();
    for (si, s) in plan.submissions.iter().enumerate() {
        for &p in &s.passes {
            out.extend(plan.passes[p].barriers.iter().map(|b| (si, b)));
        }
        out.extend(s.end_barriers.iter().map(|b| (si, b)));
    }
    out
}

fn barriers_on(plan: &Plan, image: ImageHandle) -> Vec<&Barrier> {
    barriers_in_order(plan)
        .into_iter()
        .map(|(_, b)| b)
        .filter(|b| b.resource == image.index())
        .collect()
}

/// (base_mip, mip_count, base_layer, layer_count, old_layout, new_layout)
fn image_target(b: &Barrier) -> (u32, u32, u32, u32, L, L) {
    match b.target {
        BarrierTarget::Image {
            base_mip,
            mip_count,
            base_layer,
            layer_count,
            old_layout,
            new_layout,
        } => (
            base_mip,
            mip_count,
            base_layer,
            layer_count,
            old_layout,
            new_layout,
        ),
        BarrierTarget::Buffer => panic!("expected an image barrier, got {b:?}"),
    }
}

fn layouts(b: &Barrier) -> (L, L) {
    let t = image_target(b);
    (t.4, t.5)
}

/// Whether submission `from` waits, directly or through others, on `on`.
fn waits_on(plan: &Plan, from: usize, on: usize) -> bool {
    let mut stack = vec![from];
    let mut seen = vec![false; plan.submissions.len()];
    while let Some(s) = stack.pop() {
        for w in &plan.submissions[s].waits {
            if w.submission == on {
                return true;
            }
            if !seen[w.submission] {
                seen[w.submission] = true;
                stack.push(w.submission);
            }
        }
    }
    false
}

/// Whether `from` starts after `on` finished: it, or an earlier submission
/// on its lane (a semaphore wait also holds back later work on that queue),
/// waits on `on`.
fn starts_after(plan: &Plan, from: usize, on: usize) -> bool {
    let lane = plan.submissions[from].lane;
    (0..=from)
        .filter(|&s| plan.submissions[s].lane == lane)
        .any(|s| waits_on(plan, s, on))
}

fn transient(plan: &Plan, image: ImageHandle) -> &Transient {
    plan.transients
        .iter()
        .find(|t| t.resource() == image.index())
        .unwrap_or_else(|| panic!("no transient #{}", image.index()))
}

fn concurrent_families(t: &Transient) -> &[u32] {
    match t {
        Transient::Image {
            concurrent_families,
            ..
        }
        | Transient::Buffer {
            concurrent_families,
            ..
        } => concurrent_families,
    }
}

// ---------------------------------------------------------------------------
// 1. The access table
// ---------------------------------------------------------------------------

/// One row of the spec: what an access means in Vulkan sync2 terms.
struct Row {
    stage: S,
    access: A,
    layout: L,
    image_usage: U,
    buffer_usage: B,
    writes: bool,
    reads: bool,
    for_images: bool,
    for_buffers: bool,
    graphics_queue: bool,
}

/// The spec, written out independently of `Access::info`. The match is
/// exhaustive so a new access cannot be added without a row.
#[rustfmt::skip]
fn expected(a: Access) -> Row {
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

// ---------------------------------------------------------------------------
// 2. Plans on a single graphics family
// ---------------------------------------------------------------------------

#[test]
fn read_after_read_needs_no_barrier() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", desc(1));
        let t = write_pass(&mut g, "produce", GFX, t, Access::ComputeStorageWrite);
        read_pass(&mut g, "read1", GFX, t, Access::ComputeSampledRead);
        read_pass(&mut g, "read2", GFX, t, Access::ComputeSampledRead);
        let plan = compile(&g, ONE_FAMILY, mode);

        let first = pass_barriers(&plan, "read1");
        assert_eq!(first.len(), 1, "{mode:?}: {first:?}");
        let b = first[0];
        assert_eq!(b.resource, t.index());
        assert_eq!(
            image_target(&b),
            (0, 1, 0, 1, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
        );
        assert_eq!(
            (b.src_stage, b.src_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );
        assert_eq!(
            (b.dst_stage, b.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
        );
        assert_eq!((b.src_family, b.dst_family), (IGNORED, IGNORED));
        assert!(
            pass_barriers(&plan, "read2").is_empty(),
            "{mode:?}: the second read is already visible and in layout:\n{plan}"
        );
    }
}

#[test]
fn reads_of_an_import_already_in_layout_need_no_barrier() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let i = g.import_image(
            "i",
            imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
        );
        read_pass(&mut g, "read1", GFX, i, Access::ComputeSampledRead);
        read_pass(&mut g, "read2", GFX, i, Access::ComputeSampledRead);
        let plan = compile(&g, ONE_FAMILY, mode);
        assert_eq!(plan.all_barriers().count(), 0, "{mode:?}:\n{plan}");
    }
}

#[test]
fn split_read_after_read_on_the_other_lane_waits_instead_of_barriers() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let t = write_pass(&mut g, "produce", GFX, t, Access::ComputeStorageWrite);
    read_pass(&mut g, "read1", GFX, t, Access::ComputeSampledRead);
    read_pass(&mut g, "read2", ASYNC, t, Access::ComputeSampledRead);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Split);
    assert!(pass_barriers(&plan, "read2").is_empty(), "{plan}");
    assert_eq!(plan.passes[pass_index(&plan, "read2")].lane, 1);
    assert!(waits_on(
        &plan,
        submission_of(&plan, "read2"),
        submission_of(&plan, "read1")
    ));
}

#[test]
fn write_after_read_of_an_import_is_an_execution_dependency_only() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let i = g.import_image(
            "i",
            imported(desc(1), every_usage(), Access::ComputeStorageRead, 0),
        );
        read_pass(&mut g, "read", GFX, i, Access::ComputeStorageRead);
        let _ = write_pass(&mut g, "write", GFX, i, Access::ComputeStorageWrite);
        let plan = compile(&g, ONE_FAMILY, mode);
        assert!(pass_barriers(&plan, "read").is_empty(), "{mode:?}:\n{plan}");
        let w = pass_barriers(&plan, "write");
        assert_eq!(w.len(), 1, "{mode:?}:\n{plan}");
        let b = w[0];
        assert_eq!(b.src_stage, S::COMPUTE_SHADER);
        assert_eq!(b.src_access, A::NONE, "{mode:?}: WAR needs no availability");
        assert_eq!(
            (b.dst_stage, b.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );
        assert_eq!(layouts(&b), (L::GENERAL, L::GENERAL));
        assert!(!b.is_layout_transition());
        assert!(!b.is_ownership_transfer());
    }
}

#[test]
fn write_after_read_of_a_visible_write_is_an_execution_dependency_only() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", desc(1));
        let t = write_pass(&mut g, "produce", GFX, t, Access::ComputeStorageWrite);
        read_pass(&mut g, "read", GFX, t, Access::ComputeStorageRead);
        let _ = write_pass(&mut g, "overwrite", GFX, t, Access::ComputeStorageWrite);
        let plan = compile(&g, ONE_FAMILY, mode);
        let r = pass_barriers(&plan, "read");
        assert_eq!(r.len(), 1);
        assert_eq!(
            r[0].src_access,
            A::SHADER_STORAGE_WRITE,
            "RAW needs the write"
        );
        let w = pass_barriers(&plan, "overwrite");
        assert_eq!(w.len(), 1, "{mode:?}:\n{plan}");
        let b = w[0];
        assert_eq!(b.src_stage, S::COMPUTE_SHADER);
        assert_eq!(
            b.src_access,
            A::NONE,
            "{mode:?}: the earlier write is already available; WAR needs no memory dependency"
        );
        assert_eq!(
            (b.dst_stage, b.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );
        assert_eq!(layouts(&b), (L::GENERAL, L::GENERAL));
    }
}

#[test]
fn only_fresh_contents_are_discarded() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let t = g.create_image("fresh", desc(1));
        let i = g.import_image(
            "kept",
            imported(desc(1), every_usage(), Access::FragmentSampledRead, 0),
        );
        let n = g.import_image(
            "discardable",
            imported(desc(1), every_usage(), Access::Nothing, 0),
        );
        let (t, i, n) = {
            let mut p = g.add_pass("write", GFX);
            // The next access writes, which is no reason to drop contents.
            (
                p.write(t, Access::ComputeStorageWrite),
                p.write(i, Access::ComputeStorageWrite),
                p.write(n, Access::ComputeStorageWrite),
            )
        };
        g.add_pass("read", GFX)
            .read(t, Access::FragmentSampledRead)
            .read(i, Access::FragmentSampledRead)
            .read(n, Access::FragmentSampledRead);
        g.export_image(
            i,
            ExportState {
                access: Access::ComputeStorageRead,
                queue_family: Some(0),
            },
        );
        g.export_image(
            n,
            ExportState {
                access: Access::ComputeStorageRead,
                queue_family: None,
            },
        );
        let plan = compile(&g, ONE_FAMILY, mode);

        let on_t = barriers_on(&plan, t);
        assert_eq!(layouts(on_t[0]), (L::UNDEFINED, L::GENERAL), "{mode:?}");
        assert!(on_t[1..].iter().all(|b| layouts(b).0 != L::UNDEFINED));

        let on_i = barriers_on(&plan, i);
        assert_eq!(on_i.len(), 3, "{mode:?}:\n{plan}");
        assert_eq!(layouts(on_i[0]), (L::SHADER_READ_ONLY_OPTIMAL, L::GENERAL));
        assert!(
            on_i.iter().all(|b| layouts(b).0 != L::UNDEFINED),
            "{mode:?}: an imported image must never be discarded:\n{plan}"
        );
        // The exported state is where the last barrier leaves it.
        assert_eq!(layouts(on_i[2]).1, L::GENERAL);

        let on_n = barriers_on(&plan, n);
        assert_eq!(layouts(on_n[0]), (L::UNDEFINED, L::GENERAL), "{mode:?}");
        assert!(on_n[1..].iter().all(|b| layouts(b).0 != L::UNDEFINED));
    }
}

/// g1 (graphics) -> c1 (async) -> g2 (graphics) -> c2 (async), sharing
/// transients across the lane classes.
fn ping_pong_graph(share: bool) -> (FrameGraph<'static>, [ImageHandle; 3]) {
    let mut g = FrameGraph::new();
    let a = g.create_image("a", desc(1));
    let b = g.create_image("b", desc(1));
    if share {
        g.share_concurrently(a);
        g.share_concurrently(b);
    }
    let out = g.import_image(
        "out",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let a = write_pass(&mut g, "g1", GFX, a, Access::ComputeStorageWrite);
    let b = {
        let mut p = g.add_pass("c1", ASYNC);
        p.read(a, Access::ComputeSampledRead);
        p.write(b, Access::ComputeStorageWrite)
    };
    let out = {
        let mut p = g.add_pass("g2", GFX);
        p.read(b, Access::ComputeSampledRead);
        p.write(out, Access::ComputeStorageWrite)
    };
    read_pass(&mut g, "c2", ASYNC, a, Access::ComputeSampledRead);
    g.export_image(
        out,
        ExportState {
            access: Access::FragmentSampledRead,
            queue_family: Some(0),
        },
    );
    (g, [a, b, out])
}

#[test]
fn one_family_never_transfers_ownership_or_shares_concurrently() {
    for share in [false, true] {
        for mode in MODES {
            let (g, _) = ping_pong_graph(share);
            let plan = compile(&g, ONE_FAMILY, mode);
            assert!(plan.lanes.iter().all(|l| l.family == 0));
            for b in plan.all_barriers() {
                assert!(!b.is_ownership_transfer(), "{mode:?}: {b:?}");
                assert_eq!((b.src_family, b.dst_family), (IGNORED, IGNORED));
            }
            for t in &plan.transients {
                assert!(concurrent_families(t).is_empty(), "{mode:?}: {t:?}");
            }
            if mode != LaneMode::Split {
                assert_eq!(plan.lanes.len(), 1, "{mode:?}");
                assert_eq!(plan.submissions.len(), 1, "{mode:?}:\n{plan}");
                assert!(plan.submissions[0].waits.is_empty());
            }
        }
    }
}

#[test]
fn split_mode_joins_the_two_lanes_with_semaphores() {
    let (g, _) = ping_pong_graph(false);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Split);
    assert_eq!(plan.lanes.len(), 2);
    assert_eq!(plan.lanes[1].class, QueueClass::AsyncCompute);
    assert_eq!(plan.lanes[1].family, 0);
    assert!(plan.lanes[1].same_queue_as_graphics);
    for (name, lane) in [("g1", 0), ("c1", 1), ("g2", 0), ("c2", 1)] {
        assert_eq!(plan.passes[pass_index(&plan, name)].lane, lane, "{name}");
        assert_eq!(plan.submissions[submission_of(&plan, name)].lane, lane);
    }
    // Every consumer waits on its producer on the other lane (c2 through
    // c1, which is earlier on its lane).
    for (consumer, producer) in [("c1", "g1"), ("g2", "c1"), ("c2", "g1")] {
        let (c, p) = (
            submission_of(&plan, consumer),
            submission_of(&plan, producer),
        );
        assert_ne!(c, p);
        assert!(
            starts_after(&plan, c, p),
            "'{consumer}' (submission {c}) does not wait on '{producer}' ({p}):\n{plan}"
        );
    }
    // c1 writes b without any earlier use: a direct semaphore wait, no
    // cross-lane pipeline barrier is possible.
    let c1 = submission_of(&plan, "c1");
    assert!(plan.submissions[c1]
        .waits
        .iter()
        .any(|w| w.submission == submission_of(&plan, "g1")));
}

#[test]
fn a_pass_records_all_its_barriers_in_one_batch() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let a = g.create_image("a", desc(1));
        let c = g.create_image("c", desc(1));
        let d = g.import_image(
            "depth",
            imported(
                depth_desc(),
                U::SAMPLED | U::DEPTH_STENCIL_ATTACHMENT,
                Access::DepthAttachmentWrite,
                0,
            ),
        );
        let a = write_pass(&mut g, "produce", GFX, a, Access::ComputeStorageWrite);
        let c = {
            let mut p = g.add_pass("combine", GFX);
            p.read(a, Access::ComputeSampledRead)
                .read(d, Access::ComputeSampledRead);
            p.write(c, Access::ComputeStorageWrite)
        };
        let plan = compile(&g, ONE_FAMILY, mode);
        let bs = pass_barriers(&plan, "combine");
        assert_eq!(bs.len(), 3, "{mode:?}:\n{plan}");
        let find = |h: ImageHandle| {
            let v: Vec<&Barrier> = bs.iter().filter(|b| b.resource == h.index()).collect();
            assert_eq!(v.len(), 1, "{mode:?}: one barrier per resource");
            *v[0]
        };
        let ba = find(a);
        assert_eq!(
            image_target(&ba),
            (0, 1, 0, 1, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
        );
        assert_eq!(
            (ba.src_stage, ba.src_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );
        assert_eq!(
            (ba.dst_stage, ba.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
        );

        let bd = find(d);
        assert_eq!(
            image_target(&bd),
            (
                0,
                1,
                0,
                1,
                L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                L::SHADER_READ_ONLY_OPTIMAL
            )
        );
        assert!(bd.src_stage.contains(S::LATE_FRAGMENT_TESTS), "{bd:?}");
        assert!(
            bd.src_access.contains(A::DEPTH_STENCIL_ATTACHMENT_WRITE),
            "{bd:?}"
        );
        assert_eq!(
            (bd.dst_stage, bd.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
        );

        let bc = find(c);
        assert_eq!(image_target(&bc), (0, 1, 0, 1, L::UNDEFINED, L::GENERAL));
        assert_eq!(bc.src_access, A::NONE);
        assert_eq!(
            (bc.dst_stage, bc.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );

        // Nothing about "combine"'s resources is recorded anywhere else
        // except the producer's own first transition of `a`.
        let elsewhere: Vec<_> = barriers_in_order(&plan)
            .into_iter()
            .filter(|(_, b)| !bs.contains(b))
            .map(|(_, b)| *b)
            .collect();
        assert_eq!(elsewhere.len(), 1, "{mode:?}:\n{plan}");
        assert_eq!(elsewhere[0].resource, a.index());
        assert_eq!(pass_barriers(&plan, "produce"), &elsewhere[..]);
    }
}

#[test]
fn mip_chain_is_tracked_per_subresource() {
    const MIPS: u32 = 4;
    for mode in MODES {
        let mut g = FrameGraph::new();
        let chain = g.create_image("chain", desc(MIPS));
        let mut h = g.add_pass("mip0", GFX).write_range(
            chain,
            Access::ComputeStorageWrite,
            Subresources::mip(0),
        );
        for i in 1..MIPS {
            let mut p = g.add_pass(&format!("down{i}"), GFX);
            p.read_range(h, Access::ComputeSampledRead, Subresources::mip(i - 1));
            h = p.write_range(h, Access::ComputeStorageWrite, Subresources::mip(i));
        }
        read_pass(&mut g, "sample_all", GFX, h, Access::ComputeSampledRead);
        read_pass(&mut g, "storage_all", GFX, h, Access::ComputeStorageRead);
        let plan = compile(&g, ONE_FAMILY, mode);

        let m0 = pass_barriers(&plan, "mip0");
        assert_eq!(m0.len(), 1);
        assert_eq!(image_target(&m0[0]), (0, 1, 0, 1, L::UNDEFINED, L::GENERAL));

        for i in 1..MIPS {
            let bs = pass_barriers(&plan, &format!("down{i}"));
            assert_eq!(bs.len(), 2, "{mode:?} down{i}:\n{plan}");
            let src = bs
                .iter()
                .find(|b| image_target(b).0 == i - 1)
                .expect("barrier on the source mip");
            assert_eq!(
                image_target(src),
                (i - 1, 1, 0, 1, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
            );
            assert_eq!(
                (src.src_stage, src.src_access),
                (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
            );
            assert_eq!(
                (src.dst_stage, src.dst_access),
                (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
            );
            let dst = bs
                .iter()
                .find(|b| image_target(b).0 == i)
                .expect("barrier on the written mip");
            assert_eq!(image_target(dst), (i, 1, 0, 1, L::UNDEFINED, L::GENERAL));
            assert_eq!(
                (dst.dst_stage, dst.dst_access),
                (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
            );
        }

        // Mips 0..3 are already sampled-readable; only the last needs work.
        let s = pass_barriers(&plan, "sample_all");
        assert_eq!(s.len(), 1, "{mode:?}:\n{plan}");
        assert_eq!(
            image_target(&s[0]),
            (MIPS - 1, 1, 0, 1, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
        );
        // All mips move together and merge into one range.
        let st = pass_barriers(&plan, "storage_all");
        assert_eq!(st.len(), 1, "{mode:?}:\n{plan}");
        assert_eq!(
            image_target(&st[0]),
            (0, MIPS, 0, 1, L::SHADER_READ_ONLY_OPTIMAL, L::GENERAL)
        );
        assert_eq!(st[0].src_access, A::NONE, "read -> read transition");
    }
}

#[test]
fn layers_are_tracked_and_merged() {
    let mut g = FrameGraph::new();
    let arr = g.create_image("arr", desc(2).with_layers(3));
    let h = g.add_pass("layer1", GFX).write_range(
        arr,
        Access::ComputeStorageWrite,
        Subresources::layer(1),
    );
    let h = g.add_pass("rest", GFX).write_range(
        h,
        Access::ComputeStorageWrite,
        Subresources {
            base_mip: 0,
            mip_count: 2,
            base_layer: 0,
            layer_count: 1,
        },
    );
    let h =
        g.add_pass("last", GFX)
            .write_range(h, Access::ComputeStorageWrite, Subresources::layer(2));
    read_pass(&mut g, "all", GFX, h, Access::ComputeSampledRead);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    assert_eq!(
        image_target(&pass_barriers(&plan, "layer1")[0]),
        (0, 2, 1, 1, L::UNDEFINED, L::GENERAL)
    );
    let all = pass_barriers(&plan, "all");
    assert_eq!(
        all.len(),
        1,
        "one rectangle covers 2 mips x 3 layers:\n{plan}"
    );
    assert_eq!(
        image_target(&all[0]),
        (0, 2, 0, 3, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
    );
}

// ---------------------------------------------------------------------------
// 3. A synthetic device with a distinct async-compute family
// ---------------------------------------------------------------------------

/// depth (family 0) -> async "ao" reads it, writes transient A -> graphics
/// "compose" reads A, writes an imported output exported to family 0.
fn two_family_graph() -> (FrameGraph<'static>, [ImageHandle; 3]) {
    let mut g = FrameGraph::new();
    let depth = g.import_image(
        "depth",
        imported(
            depth_desc(),
            U::SAMPLED | U::DEPTH_STENCIL_ATTACHMENT,
            Access::DepthAttachmentWrite,
            0,
        ),
    );
    let out = g.import_image(
        "out",
        imported(desc(1), every_usage(), Access::FragmentSampledRead, 0),
    );
    let a = g.create_image("ao", desc(1));
    let a = {
        let mut p = g.add_pass("ao", ASYNC);
        p.read(depth, Access::ComputeSampledRead);
        p.write(a, Access::ComputeStorageWrite)
    };
    let out = {
        let mut p = g.add_pass("compose", GFX);
        p.read(a, Access::FragmentSampledRead);
        p.write(out, Access::ColorAttachmentWrite)
    };
    g.export_image(
        out,
        ExportState {
            access: Access::FragmentSampledRead,
            queue_family: Some(0),
        },
    );
    (g, [depth, a, out])
}

/// An ownership-transfer barrier and where it is recorded.
#[derive(Debug, Clone, Copy)]
struct Transfer {
    submission: usize,
    family: u32,
    barrier: Barrier,
}

fn transfers(plan: &Plan) -> (Vec<Transfer>, Vec<Transfer>) {
    let mut releases = Vec::new();
    let mut acquires = Vec::new();
    for (si, b) in barriers_in_order(plan) {
        if !b.is_ownership_transfer() {
            continue;
        }
        let family = plan.lanes[plan.submissions[si].lane].family;
        let t = Transfer {
            submission: si,
            family,
            barrier: *b,
        };
        if b.src_family == family {
            releases.push(t);
        } else {
            assert_eq!(b.dst_family, family, "transfer on neither side: {b:?}");
            acquires.push(t);
        }
    }
    (releases, acquires)
}

#[test]
fn two_families_release_and_acquire_every_cross_lane_image() {
    let (g, [depth, a, out]) = two_family_graph();
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    assert_eq!(plan.lanes.len(), 2);
    assert_eq!((plan.lanes[0].class, plan.lanes[0].family), (GFX, 0));
    assert_eq!((plan.lanes[1].class, plan.lanes[1].family), (ASYNC, 1));
    assert!(!plan.lanes[1].same_queue_as_graphics);
    assert_eq!(plan.passes[pass_index(&plan, "ao")].lane, 1);
    assert_eq!(plan.passes[pass_index(&plan, "compose")].lane, 0);

    let (releases, acquires) = transfers(&plan);
    // depth: family 0 -> 1 for "ao"; A: family 1 -> 0 for "compose".
    for (image, from, to, old, new, pass) in [
        (
            depth,
            0,
            1,
            L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
            L::SHADER_READ_ONLY_OPTIMAL,
            "ao",
        ),
        (a, 1, 0, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL, "compose"),
    ] {
        let rel: Vec<_> = releases
            .iter()
            .filter(|t| t.barrier.resource == image.index())
            .collect();
        let acq: Vec<_> = acquires
            .iter()
            .filter(|t| t.barrier.resource == image.index())
            .collect();
        assert_eq!(
            (rel.len(), acq.len()),
            (1, 1),
            "#{}:\n{plan}",
            image.index()
        );
        let (r, q) = (rel[0], acq[0]);
        assert_eq!((r.barrier.src_family, r.barrier.dst_family), (from, to));
        assert_eq!((q.barrier.src_family, q.barrier.dst_family), (from, to));
        assert_eq!(r.family, from, "release recorded on the source family");
        assert_eq!(q.family, to, "acquire recorded on the destination family");
        assert_eq!(image_target(&r.barrier), (0, 1, 0, 1, old, new));
        assert_eq!(image_target(&q.barrier), image_target(&r.barrier));
        assert!(
            waits_on(&plan, q.submission, r.submission),
            "acquire in {} does not wait on release in {}:\n{plan}",
            q.submission,
            r.submission
        );
        assert!(
            pass_barriers(&plan, pass).contains(&q.barrier),
            "the acquire is in the consuming pass's batch"
        );
        assert_eq!(
            q.barrier.src_access,
            A::NONE,
            "acquire makes nothing available"
        );
        assert_eq!(
            (r.barrier.dst_stage, r.barrier.dst_access),
            (S::NONE, A::NONE),
            "release has no second scope"
        );
    }
    let depth_release = releases
        .iter()
        .find(|t| t.barrier.resource == depth.index())
        .unwrap();
    assert!(depth_release
        .barrier
        .src_stage
        .contains(S::LATE_FRAGMENT_TESTS));
    assert!(depth_release
        .barrier
        .src_access
        .contains(A::DEPTH_STENCIL_ATTACHMENT_WRITE));
    let a_release = releases
        .iter()
        .find(|t| t.barrier.resource == a.index())
        .unwrap();
    assert_eq!(a_release.barrier.src_access, A::SHADER_STORAGE_WRITE);
    assert_eq!(
        a_release.submission,
        submission_of(&plan, "ao"),
        "A is released right after the pass that wrote it"
    );

    // The output never leaves family 0 and ends sampled-readable.
    assert!(barriers_on(&plan, out)
        .iter()
        .all(|b| !b.is_ownership_transfer()));
    assert_eq!(
        layouts(barriers_on(&plan, out).last().unwrap()).1,
        L::SHADER_READ_ONLY_OPTIMAL
    );
    assert!(concurrent_families(transient(&plan, a)).is_empty());
}

#[test]
fn share_concurrently_replaces_ownership_transfers() {
    let (g, [a, b, _]) = ping_pong_graph(true);
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    for h in [a, b] {
        assert_eq!(concurrent_families(transient(&plan, h)), &[0, 1]);
        assert!(
            barriers_on(&plan, h)
                .iter()
                .all(|x| !x.is_ownership_transfer()),
            "{plan}"
        );
    }
    // Still ordered by semaphores.
    assert!(waits_on(
        &plan,
        submission_of(&plan, "g2"),
        submission_of(&plan, "c1")
    ));

    let (g, [a, b, _]) = ping_pong_graph(false);
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    assert!(plan
        .transients
        .iter()
        .all(|t| concurrent_families(t).is_empty()));
    for h in [a, b] {
        let (rel, acq) = transfers(&plan);
        assert!(
            rel.iter().any(|t| t.barrier.resource == h.index())
                && acq.iter().any(|t| t.barrier.resource == h.index()),
            "EXCLUSIVE #{} crosses families without a transfer:\n{plan}",
            h.index()
        );
    }
}

#[test]
fn share_concurrently_on_one_family_stays_exclusive() {
    let mut g = FrameGraph::new();
    let a = g.create_image("a", desc(1));
    g.share_concurrently(a);
    let a = write_pass(&mut g, "w", ASYNC, a, Access::ComputeStorageWrite);
    read_pass(&mut g, "r", ASYNC, a, Access::ComputeSampledRead);
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    assert!(concurrent_families(transient(&plan, a)).is_empty());
}

#[test]
fn release_waits_for_reads_on_the_owning_lane() {
    // An import read in place on the graphics lane (no barrier, so the
    // caller's own use stays its last "write"), then written on the compute
    // family: the release must come after the graphics read, not before.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    read_pass(&mut g, "read", GFX, i, Access::ComputeSampledRead);
    let _ = write_pass(&mut g, "write", ASYNC, i, Access::ComputeStorageWrite);
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    let (rel, acq) = transfers(&plan);
    assert_eq!((rel.len(), acq.len()), (1, 1), "{plan}");
    let read_sub = submission_of(&plan, "read");
    assert!(
        rel[0].submission >= read_sub && plan.submissions[rel[0].submission].lane == 0,
        "release in submission {} precedes the read in {read_sub}:\n{plan}",
        rel[0].submission
    );
    assert!(waits_on(&plan, submission_of(&plan, "write"), read_sub));
}

#[test]
fn exports_are_recorded_on_the_owning_family() {
    // Written on the compute family and exported without naming a family:
    // the final transition must run on a compute-family submission.
    for family in [None, Some(1)] {
        let mut g = FrameGraph::new();
        let i = g.import_image(
            "i",
            imported(desc(1), every_usage(), Access::ComputeSampledRead, 1),
        );
        let i = write_pass(&mut g, "write", ASYNC, i, Access::ComputeStorageWrite);
        g.export_image(
            i,
            ExportState {
                access: Access::ComputeSampledRead,
                queue_family: family,
            },
        );
        let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
        let last = barriers_in_order(&plan)
            .into_iter()
            .rfind(|(_, b)| b.resource == i.index())
            .unwrap();
        assert_eq!(layouts(last.1), (L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL));
        assert!(!last.1.is_ownership_transfer());
        assert_eq!(
            plan.lanes[plan.submissions[last.0].lane].family, 1,
            "{family:?}: a family-0 queue cannot transition a family-1 image:\n{plan}"
        );
    }
    // Exported to the graphics family: release on 1, acquire on 0.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 1),
    );
    let i = write_pass(&mut g, "write", ASYNC, i, Access::ComputeStorageWrite);
    g.export_image(
        i,
        ExportState {
            access: Access::FragmentSampledRead,
            queue_family: Some(0),
        },
    );
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    let (rel, acq) = transfers(&plan);
    assert_eq!((rel.len(), acq.len()), (1, 1), "{plan}");
    assert_eq!((rel[0].family, acq[0].family), (1, 0));
    assert!(waits_on(&plan, acq[0].submission, rel[0].submission));
    assert_eq!(acq[0].submission, plan.submissions.len() - 1, "on the exit");
}

#[test]
fn every_lane_starts_after_the_entry() {
    // The async lane's only pass depends on nothing; the caller's waits (and
    // the previous frame's exit) are on the entry, so lane 1 must wait on it
    // even when its empty prologue is dropped.
    for (queues, mode) in [
        (ONE_FAMILY, LaneMode::Split),
        (TWO_FAMILIES, LaneMode::Auto),
    ] {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", desc(1));
        let u = g.create_image("u", desc(1));
        let _ = write_pass(&mut g, "alone", ASYNC, t, Access::ComputeStorageWrite);
        let _ = write_pass(&mut g, "gfx", GFX, u, Access::ComputeStorageWrite);
        let plan = compile(&g, queues, mode);
        for s in 1..plan.submissions.len() {
            assert!(
                starts_after(&plan, s, 0),
                "{mode:?}: submission {s} may start before the entry:\n{plan}"
            );
        }
        let alone = submission_of(&plan, "alone");
        assert!(plan.submissions[alone]
            .waits
            .iter()
            .any(|w| w.submission == 0));
    }
}

#[test]
fn concurrent_imports_never_transfer_ownership() {
    // QUEUE_FAMILY_IGNORED: the caller created the image CONCURRENT.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "shared",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, IGNORED),
    );
    let i = write_pass(&mut g, "write", GFX, i, Access::ComputeStorageWrite);
    read_pass(&mut g, "read", ASYNC, i, Access::ComputeSampledRead);
    g.export_image(
        i,
        ExportState {
            access: Access::ComputeStorageRead,
            queue_family: Some(1),
        },
    );
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    assert!(
        plan.all_barriers().all(|b| !b.is_ownership_transfer()),
        "{plan}"
    );
    assert!(starts_after(
        &plan,
        submission_of(&plan, "read"),
        submission_of(&plan, "write")
    ));

    // An export naming QUEUE_FAMILY_IGNORED hands nothing over either.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let i = write_pass(&mut g, "write", GFX, i, Access::ComputeStorageWrite);
    g.export_image(
        i,
        ExportState {
            access: Access::ComputeSampledRead,
            queue_family: Some(IGNORED),
        },
    );
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    assert!(
        plan.all_barriers().all(|b| !b.is_ownership_transfer()),
        "{plan}"
    );
}

#[test]
fn two_accesses_of_one_subresource_in_a_pass_are_one() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", desc(1));
        let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
        let t = {
            let mut p = g.add_pass("rw", GFX);
            p.read(t, Access::ComputeStorageRead);
            p.write(t, Access::ComputeStorageWrite)
        };
        read_pass(&mut g, "r", GFX, t, Access::ComputeStorageRead);
        let plan = compile(&g, ONE_FAMILY, mode);
        let rw = pass_barriers(&plan, "rw");
        assert_eq!(rw.len(), 1, "{mode:?}:\n{plan}");
        assert_eq!(rw[0].src_access, A::SHADER_STORAGE_WRITE);
        assert_eq!(
            rw[0].dst_access,
            A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
            "both accesses are made visible"
        );
        // "rw"'s own write is not covered by the barrier before it.
        let r = pass_barriers(&plan, "r");
        assert_eq!(r.len(), 1, "{mode:?}:\n{plan}");
        assert!(
            r[0].src_access.contains(A::SHADER_STORAGE_WRITE),
            "{:?}",
            r[0]
        );
        assert_eq!(r[0].dst_access, A::SHADER_STORAGE_READ);
    }
}

// ---------------------------------------------------------------------------
// 4. Errors, not panics
// ---------------------------------------------------------------------------

#[test]
fn reading_a_never_written_transient_is_an_error() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    read_pass(&mut g, "reader", GFX, t, Access::ComputeSampledRead);
    assert_eq!(
        graph_error(&g),
        GraphError::ReadBeforeWrite {
            pass: "reader".into(),
            resource: "t".into()
        }
    );
}

#[test]
fn reading_a_never_written_mip_is_an_error() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(3));
    let t =
        g.add_pass("mip0", GFX)
            .write_range(t, Access::ComputeStorageWrite, Subresources::mip(0));
    read_pass(&mut g, "reader", GFX, t, Access::ComputeSampledRead);
    assert_eq!(
        graph_error(&g),
        GraphError::ReadBeforeWrite {
            pass: "reader".into(),
            resource: "t".into()
        }
    );
}

#[test]
fn a_cycle_through_after_is_an_error() {
    let mut g = FrameGraph::new();
    {
        let mut p = g.add_pass("selfish", GFX);
        let me = p.id();
        p.after(me);
    }
    assert!(matches!(graph_error(&g), GraphError::Cycle(s) if s.contains("selfish")));

    // A data edge one way and an `after` the other way. A forward PassId can
    // only come from elsewhere; ids are plain indices.
    let forward = {
        let mut other = FrameGraph::new();
        other.add_pass("x", GFX);
        let id = other.add_pass("y", GFX).id();
        id
    };
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let t = g
        .add_pass("first", GFX)
        .after(forward)
        .write(t, Access::ComputeStorageWrite);
    read_pass(&mut g, "second", GFX, t, Access::ComputeSampledRead);
    assert!(matches!(graph_error(&g), GraphError::Cycle(_)));

    // An `after` naming no pass at all.
    let mut g = FrameGraph::new();
    g.add_pass("lonely", GFX).after(forward);
    assert!(matches!(graph_error(&g), GraphError::Cycle(s) if s.contains("unknown")));
}

#[test]
fn a_handle_from_another_graph_is_an_error() {
    let mut other = FrameGraph::new();
    let _pad = other.create_image("pad", desc(1));
    let foreign = other.create_image("foreign", desc(1));
    let mut g = FrameGraph::new();
    let _own = g.create_image("own", desc(1));
    let _own2 = g.create_image("own2", desc(1));
    let _ = write_pass(&mut g, "user", GFX, foreign, Access::ComputeStorageWrite);
    assert_eq!(
        graph_error(&g),
        GraphError::ForeignHandle {
            pass: "user".into(),
            index: foreign.index()
        }
    );
    // Exporting one is caught too.
    let mut g = FrameGraph::new();
    g.export_image(
        foreign,
        ExportState {
            access: Access::General,
            queue_family: None,
        },
    );
    assert!(matches!(graph_error(&g), GraphError::ForeignHandle { .. }));
}

#[test]
fn formats_that_cannot_be_storage_images_are_errors() {
    for format in [vk::Format::D32_SFLOAT, vk::Format::R8G8B8_SRGB] {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", ImageDesc::new_2d(8, 8, format));
        let _ = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
        match graph_error(&g) {
            GraphError::FormatUsage {
                pass,
                resource,
                format: f,
                access,
                ..
            } => {
                assert_eq!((pass.as_str(), resource.as_str()), ("w", "t"));
                assert_eq!((f, access), (format, Access::ComputeStorageWrite));
            }
            other => panic!("{format:?}: expected FormatUsage, got {other:?}"),
        }
    }
    // A colour format as a depth attachment.
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let _ = write_pass(&mut g, "w", GFX, t, Access::DepthAttachmentWrite);
    assert!(matches!(graph_error(&g), GraphError::FormatUsage { .. }));
}

#[test]
fn zero_extents_are_errors() {
    for d in [
        ImageDesc::new_2d(0, 16, COLOR),
        ImageDesc::new_2d(16, 0, COLOR),
        desc(0),
        desc(1).with_layers(0),
    ] {
        let mut g = FrameGraph::new();
        let t = g.create_image("zero", d);
        let _ = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
        assert!(
            matches!(graph_error(&g), GraphError::ZeroExtent { resource, .. } if resource == "zero"),
            "{d:?}"
        );
    }
}

#[test]
fn impossible_image_descriptions_are_errors_before_compile_models_them() {
    // Each would have the compiler keep state for every subresource (the
    // huge ones panicked with "capacity overflow" or aborted allocating
    // hundreds of gigabytes), or hand Vulkan an image no device can make.
    let huge = ImageDesc::new_2d(u32::MAX, u32::MAX, COLOR);
    let cases: [(&str, ImageDesc, &str, bool); 7] = [
        ("huge import", huge, "extent.width", true),
        (
            "layer import",
            desc(1).with_layers(u32::MAX),
            "array_layers",
            true,
        ),
        (
            "mips and layers",
            ImageDesc::new_2d(1 << 16, 1 << 16, COLOR)
                .with_mips(17)
                .with_layers(1 << 20),
            "array_layers",
            true,
        ),
        (
            "long chain",
            ImageDesc::new_2d(16, 16, COLOR).with_mips(32),
            "mip_levels",
            false,
        ),
        (
            "layered 3d",
            ImageDesc {
                extent: vk::Extent3D {
                    width: 8,
                    height: 8,
                    depth: 8,
                },
                ..desc(1)
            }
            .with_layers(2),
            "array_layers",
            false,
        ),
        (
            "no format",
            ImageDesc::new_2d(16, 16, vk::Format::UNDEFINED),
            "format",
            false,
        ),
        (
            "deep 3d",
            ImageDesc {
                extent: vk::Extent3D {
                    width: 8,
                    height: 8,
                    depth: 1 << 20,
                },
                ..desc(1)
            },
            "extent.depth",
            false,
        ),
    ];
    for (name, d, field, import) in cases {
        let mut g = FrameGraph::new();
        let h = if import {
            g.import_image(
                name,
                imported(d, every_usage(), Access::ComputeSampledRead, 0),
            )
        } else {
            g.create_image(name, d)
        };
        let _ = write_pass(&mut g, "w", GFX, h, Access::ComputeStorageWrite);
        match graph_error(&g) {
            GraphError::ImpossibleImage { resource, problem } => {
                assert_eq!(resource, name);
                assert_eq!(problem.field, field, "{name}: {problem}");
                let text = problem.to_string();
                assert!(
                    text.contains(&problem.value) && !problem.fix.is_empty(),
                    "{text}"
                );
            }
            other => panic!("{name}: expected ImpossibleImage, got {other}"),
        }
    }
    // The largest images real devices make still compile.
    let mut g = FrameGraph::new();
    let big = ImageDesc::new_2d(32768, 32768, COLOR)
        .with_mips(16)
        .with_layers(8192);
    let i = g.import_image(
        "big",
        imported(big, every_usage(), Access::ComputeSampledRead, 0),
    );
    let _ = write_pass(&mut g, "w", GFX, i, Access::ComputeStorageWrite);
    g.compile(&ONE_FAMILY, LaneMode::Single).unwrap();
}

#[test]
fn the_checker_notices_a_narrowed_wait_stage() {
    let (g, _) = ping_pong_graph(false);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Split);
    let c1 = submission_of(&plan, "c1");
    assert!(!plan.submissions[c1].waits.is_empty());
    let with_wait_stage = |stage: S| {
        let mut p = plan.clone();
        for w in &mut p.submissions[c1].waits {
            w.stage = stage;
        }
        check_plan(&g, &p)
    };
    // c1 reads g1's write in its compute shader: a wait that holds back
    // only copies leaves that read racing the write.
    let problems = with_wait_stage(S::COPY);
    assert!(
        problems
            .iter()
            .any(|p| p.message.contains("c1") && p.kind == FindingKind::Hazard),
        "{problems:?}"
    );
    // The stage the read runs in, or TOP_OF_PIPE (every stage, in a wait's
    // second scope), is enough.
    for stage in [S::COMPUTE_SHADER, S::TOP_OF_PIPE, S::ALL_COMMANDS] {
        let problems = with_wait_stage(stage);
        assert!(problems.is_empty(), "{stage:?}: {problems:?}");
    }
    // BOTTOM_OF_PIPE in a second scope is no stage at all.
    let problems = with_wait_stage(S::BOTTOM_OF_PIPE);
    assert!(
        problems
            .iter()
            .any(|p| p.message.contains("c1") && p.kind == FindingKind::Hazard),
        "{problems:?}"
    );
    // The classic race: a layout transition whose first scope is
    // TOP_OF_PIPE (no stage) is not ordered after the semaphore wait, even
    // one at ALL_COMMANDS.
    let c1 = pass_index(&plan, "c1");
    let t = plan.passes[c1]
        .barriers
        .iter()
        .position(|b| b.is_layout_transition())
        .expect("c1 transitions g1's image for its read");
    let mut racing = plan.clone();
    racing.passes[c1].barriers[t].src_stage = S::TOP_OF_PIPE;
    let problems = check_plan(&g, &racing);
    assert!(
        problems.iter().any(|p| p.kind == FindingKind::Hazard),
        "{problems:?}"
    );
}

#[test]
fn the_checker_notices_graphics_stages_on_the_compute_family() {
    let (g, _) = two_family_graph();
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    let on_compute = |si: usize| plan.lanes[plan.submissions[si].lane].family == 1;
    let si = (0..plan.submissions.len())
        .find(|&si| on_compute(si) && !plan.submissions[si].end_barriers.is_empty())
        .expect("the compute lane releases the AO image at its end");
    let mut widened = plan.clone();
    widened.submissions[si].end_barriers[0].dst_stage |= S::FRAGMENT_SHADER;
    let problems = check_plan(&g, &widened);
    assert!(
        problems
            .iter()
            .any(|p| p.kind == FindingKind::UnsupportedStage),
        "{problems:?}"
    );
    // The same widening on the graphics family is legal there.
    let gi = (0..plan.submissions.len())
        .find(|&si| !on_compute(si) && !plan.submissions[si].waits.is_empty())
        .expect("the graphics lane waits for the compute lane");
    let mut graphics = plan.clone();
    graphics.submissions[gi].waits[0].stage |= S::FRAGMENT_SHADER;
    assert!(check_plan(&g, &graphics).is_empty());
    // A wait on the compute family at a fragment stage is not.
    let ci = (0..plan.submissions.len())
        .find(|&si| on_compute(si) && !plan.submissions[si].waits.is_empty())
        .expect("the compute lane waits for the entry submission");
    let mut wait = plan.clone();
    wait.submissions[ci].waits[0].stage = S::FRAGMENT_SHADER;
    let problems = check_plan(&g, &wait);
    assert!(
        problems
            .iter()
            .any(|p| p.kind == FindingKind::UnsupportedStage),
        "{problems:?}"
    );
}

#[test]
fn a_stale_handle_is_an_error() {
    let mut g = FrameGraph::new();
    let v0 = g.create_image("t", desc(1));
    let v1 = write_pass(&mut g, "w", GFX, v0, Access::ComputeStorageWrite);
    assert_eq!((v0.version(), v1.version()), (0, 1));
    assert_eq!(v0.index(), v1.index());
    read_pass(&mut g, "late", GFX, v0, Access::ComputeSampledRead);
    assert_eq!(
        graph_error(&g),
        GraphError::StaleHandle {
            pass: "late".into(),
            resource: "t".into(),
            used: 0,
            current: 1
        }
    );
}

#[test]
fn an_import_lacking_a_usage_is_an_error() {
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "sampled_only",
        imported(desc(1), U::SAMPLED, Access::ComputeSampledRead, 0),
    );
    read_pass(&mut g, "ok", GFX, i, Access::ComputeSampledRead);
    let _ = write_pass(&mut g, "bad", GFX, i, Access::ComputeStorageWrite);
    match graph_error(&g) {
        GraphError::BadAccess {
            pass,
            resource,
            access,
            ..
        } => {
            assert_eq!((pass.as_str(), resource.as_str()), ("bad", "sampled_only"));
            assert_eq!(access, Access::ComputeStorageWrite);
        }
        other => panic!("expected BadAccess, got {other:?}"),
    }
}

/// An import's claimed `current` state is checked against its usage and
/// format at compile, before any barrier is built from it: depth
/// attachment state on an image without that usage (what the crate's own
/// example once claimed) or with a colour format, and a storage state on
/// a sampled-only image.
#[test]
fn an_import_claiming_a_state_it_was_not_created_for_is_refused() {
    let depth_desc = ImageDesc::new_2d(8, 8, vk::Format::D32_SFLOAT);
    for (claimed_desc, usage, current, missing) in [
        (
            depth_desc,
            U::SAMPLED | U::TRANSFER_DST,
            Access::DepthAttachmentWrite,
            "DEPTH_STENCIL_ATTACHMENT",
        ),
        (
            desc(1),
            every_usage(),
            Access::DepthAttachmentWrite,
            "a depth format",
        ),
        (desc(1), U::SAMPLED, Access::ComputeStorageWrite, "STORAGE"),
    ] {
        let mut g = FrameGraph::new();
        let i = g.import_image("claimed", imported(claimed_desc, usage, current, 0));
        read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
        match graph_error(&g) {
            e @ GraphError::ImportedStateUnsupported { .. } => {
                let text = e.to_string();
                assert!(
                    text.contains("'claimed'")
                        && text.contains(&format!("{current:?}"))
                        && text.contains(missing),
                    "{text}"
                );
            }
            other => panic!("expected ImportedStateUnsupported, got {other:?}"),
        }
    }
    // The same claims on images made for them compile.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "depth",
        imported(
            depth_desc,
            U::SAMPLED | U::DEPTH_STENCIL_ATTACHMENT,
            Access::DepthAttachmentWrite,
            0,
        ),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
    g.compile(&ONE_FAMILY, LaneMode::Single).unwrap();
}

#[test]
fn misdeclared_accesses_are_errors() {
    // A write access passed to read().
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeStorageWrite);
    assert!(matches!(graph_error(&g), GraphError::BadAccess { .. }));
    // Nothing as a pass access.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    read_pass(&mut g, "r", GFX, i, Access::Nothing);
    assert!(matches!(graph_error(&g), GraphError::BadAccess { .. }));
    // A graphics-pipeline access on the async lane.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    read_pass(&mut g, "r", ASYNC, i, Access::FragmentSampledRead);
    assert!(matches!(
        g.compile(&ONE_FAMILY, LaneMode::Split),
        Err(vkao::Error::Graph(GraphError::BadAccess { .. }))
    ));
    // Exporting to Nothing (UNDEFINED), or to a layout the usage forbids.
    for (usage, access, says) in [
        (every_usage(), Access::Nothing, "Nothing is no state"),
        (
            U::STORAGE,
            Access::ComputeSampledRead,
            "lacks the usage flag",
        ),
    ] {
        let mut g = FrameGraph::new();
        let i = g.import_image("i", imported(desc(1), usage, Access::ComputeStorageRead, 0));
        g.export_image(
            i,
            ExportState {
                access,
                queue_family: None,
            },
        );
        let e = graph_error(&g);
        assert!(
            matches!(e, GraphError::BadAccess { .. }) && e.to_string().contains(says),
            "{e}"
        );
    }
    // Exporting a transient.
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
    g.export_image(
        t,
        ExportState {
            access: Access::ComputeSampledRead,
            queue_family: None,
        },
    );
    assert!(matches!(graph_error(&g), GraphError::BadAccess { .. }));
}

#[test]
fn one_subresource_in_two_layouts_in_one_pass_is_an_error() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(2));
    let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
    {
        let mut p = g.add_pass("both", GFX);
        p.read(t, Access::ComputeSampledRead);
        let _ = p.write_range(t, Access::ComputeStorageWrite, Subresources::mip(1));
    }
    assert!(
        matches!(graph_error(&g), GraphError::BadAccess { ref pass, .. } if pass == "both"),
        "{:?}",
        g.compile(&ONE_FAMILY, LaneMode::Single)
    );
}

#[test]
fn subresources_out_of_range_are_errors() {
    for range in [
        Subresources::mip(4),
        Subresources {
            base_mip: 2,
            mip_count: 3,
            ..Subresources::ALL
        },
        Subresources::layer(1),
        Subresources {
            mip_count: 0,
            ..Subresources::ALL
        },
    ] {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", desc(4));
        let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
        g.add_pass("r", GFX)
            .read_range(t, Access::ComputeSampledRead, range);
        match graph_error(&g) {
            GraphError::SubresourceOutOfRange {
                pass, mips, layers, ..
            } => assert_eq!((pass.as_str(), mips, layers), ("r", 4, 1)),
            other => panic!("{range:?}: expected SubresourceOutOfRange, got {other:?}"),
        }
    }
}

#[test]
fn a_graphics_access_claimed_on_the_compute_family_is_an_error() {
    // The release vkao would record for it names fragment stages on a
    // compute-only queue (the plan checker found this on random graphs).
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "lit",
        imported(desc(1), every_usage(), Access::FragmentSampledRead, 1),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
    match g.compile(&TWO_FAMILIES, LaneMode::Auto) {
        Err(vkao::Error::Graph(GraphError::GraphicsAccessOnComputeFamily {
            resource,
            family,
            ..
        })) => {
            assert_eq!((resource.as_str(), family), ("lit", 1));
        }
        other => panic!("expected GraphicsAccessOnComputeFamily, got {other:?}"),
    }
    // The same access claimed on the graphics family compiles.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "lit",
        imported(desc(1), every_usage(), Access::FragmentSampledRead, 0),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
    compile(&g, TWO_FAMILIES, LaneMode::Auto);
}

#[test]
fn an_import_on_an_unknown_family_is_an_error() {
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 5),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
    assert!(matches!(
        graph_error(&g),
        GraphError::UnknownQueueFamily { family: 5, .. }
    ));
}

// ---------------------------------------------------------------------------
// 5. The checker, and random graphs
// ---------------------------------------------------------------------------

#[test]
fn the_checker_notices_a_missing_barrier() {
    // A layout transition.
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
    read_pass(&mut g, "r", GFX, t, Access::ComputeSampledRead);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    let r = pass_index(&plan, "r");
    assert_eq!(plan.passes[r].barriers.len(), 1);
    plan.passes[r].barriers.clear();
    let problems = check_plan(&g, &plan);
    assert!(
        problems.iter().any(|p| p.kind == FindingKind::Layout),
        "{problems:?}"
    );

    // A pure memory dependency (same layout).
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
    read_pass(&mut g, "r", GFX, t, Access::ComputeStorageRead);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    let r = pass_index(&plan, "r");
    assert_eq!(plan.passes[r].barriers.len(), 1);
    assert!(!plan.passes[r].barriers[0].is_layout_transition());
    plan.passes[r].barriers.clear();
    let problems = check_plan(&g, &plan);
    assert!(
        problems.iter().any(|p| p.kind == FindingKind::Hazard),
        "{problems:?}"
    );

    // A write-after-read execution dependency.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeStorageRead, 0),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeStorageRead);
    let _ = write_pass(&mut g, "w", GFX, i, Access::ComputeStorageWrite);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    let w = pass_index(&plan, "w");
    plan.passes[w].barriers.clear();
    assert!(!check_plan(&g, &plan).is_empty());

    // A semaphore wait between lanes.
    let (g, _) = ping_pong_graph(false);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Split);
    let c1 = submission_of(&plan, "c1");
    plan.submissions[c1].waits.clear();
    assert!(!check_plan(&g, &plan).is_empty());

    // An ownership release.
    let (g, _) = two_family_graph();
    let mut plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    let (rel, _) = transfers(&plan);
    let s = rel[0].submission;
    let keep: Vec<Barrier> = plan.submissions[s]
        .end_barriers
        .iter()
        .filter(|b| **b != rel[0].barrier)
        .copied()
        .collect();
    plan.submissions[s].end_barriers = keep;
    for p in &mut plan.passes {
        p.barriers.retain(|b| *b != rel[0].barrier);
    }
    assert!(!check_plan(&g, &plan).is_empty());

    // A barrier that discards an import's contents.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let _ = write_pass(&mut g, "w", GFX, i, Access::ComputeStorageWrite);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    let w = pass_index(&plan, "w");
    if let BarrierTarget::Image { old_layout, .. } = &mut plan.passes[w].barriers[0].target {
        *old_layout = L::UNDEFINED;
    }
    assert!(
        check_plan(&g, &plan)
            .iter()
            .any(|p| p.kind == FindingKind::Contents),
        "{:?}",
        check_plan(&g, &plan)
    );
}

#[test]
fn the_checker_notices_a_transition_on_the_wrong_family() {
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 1),
    );
    let i = write_pass(&mut g, "write", ASYNC, i, Access::ComputeStorageWrite);
    g.export_image(
        i,
        ExportState {
            access: Access::ComputeSampledRead,
            queue_family: None,
        },
    );
    let mut plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    // Move the final transition onto the exit (family 0).
    let (si, b) = barriers_in_order(&plan)
        .into_iter()
        .rfind(|(_, b)| b.resource == i.index())
        .map(|(s, b)| (s, *b))
        .unwrap();
    plan.submissions[si].end_barriers.retain(|x| *x != b);
    let exit = plan.submissions.len() - 1;
    assert_eq!(plan.submissions[exit].lane, 0);
    plan.submissions[exit].end_barriers.push(b);
    assert!(
        check_plan(&g, &plan)
            .iter()
            .any(|p| p.kind == FindingKind::Ownership),
        "{:?}",
        check_plan(&g, &plan)
    );
}

/// Imported images may start in these states.
const IMPORT_STATES: [Access; 7] = [
    Access::Nothing,
    Access::ComputeSampledRead,
    Access::ComputeStorageRead,
    Access::ComputeStorageWrite,
    Access::ComputeStorageReadWrite,
    Access::FragmentSampledRead,
    Access::General,
];
const EXPORT_STATES: [Access; 4] = [
    Access::ComputeSampledRead,
    Access::FragmentSampledRead,
    Access::ComputeStorageRead,
    Access::General,
];
/// Accesses of random passes; async-compute passes use the first four.
const PASS_ACCESSES: [Access; 8] = [
    Access::ComputeSampledRead,
    Access::ComputeStorageRead,
    Access::ComputeStorageWrite,
    Access::ComputeStorageReadWrite,
    Access::FragmentSampledRead,
    Access::ColorAttachmentWrite,
    Access::TransferSrc,
    Access::TransferDst,
];

#[derive(Debug, Clone)]
struct ImportSpec {
    current: usize,
    /// 0: graphics family, 1: compute family, 2: QUEUE_FAMILY_IGNORED.
    family: u8,
    /// (state, 0: keep family, 1: graphics, 2: compute, 3: a foreign
    /// family, 4: QUEUE_FAMILY_IGNORED).
    export: Option<(usize, u8)>,
}

#[derive(Debug, Clone)]
struct ResSpec {
    buffer: bool,
    mips: u32,
    layers: u32,
    import: Option<ImportSpec>,
    concurrent: bool,
}

#[derive(Debug, Clone)]
struct AccessSpec {
    resource: usize,
    access: usize,
    whole: bool,
    mips: (u32, u32),
    layers: (u32, u32),
}

#[derive(Debug, Clone)]
struct PassSpec {
    async_lane: bool,
    accesses: Vec<AccessSpec>,
    after: Vec<usize>,
}

#[derive(Debug, Clone)]
struct Recipe {
    resources: Vec<ResSpec>,
    passes: Vec<PassSpec>,
}

fn recipe() -> impl Strategy<Value = Recipe> {
    let import = (
        0..IMPORT_STATES.len(),
        0u8..3,
        proptest::option::of((0..EXPORT_STATES.len(), 0u8..5)),
    )
        .prop_map(|(current, family, export)| ImportSpec {
            current,
            family,
            export,
        });
    let resource = (
        proptest::bool::weighted(0.25),
        1u32..=4,
        1u32..=2,
        proptest::option::of(import),
        any::<bool>(),
    )
        .prop_map(|(buffer, mips, layers, import, concurrent)| ResSpec {
            buffer,
            mips,
            layers,
            import,
            concurrent,
        });
    let access = (
        0usize..64,
        0..PASS_ACCESSES.len(),
        any::<bool>(),
        (0u32..4, 0u32..4),
        (0u32..2, 0u32..2),
    )
        .prop_map(|(resource, access, whole, mips, layers)| AccessSpec {
            resource,
            access,
            whole,
            mips,
            layers,
        });
    let pass = (
        any::<bool>(),
        proptest::collection::vec(access, 1..=4),
        proptest::collection::vec(0usize..64, 0..=2),
    )
        .prop_map(|(async_lane, accesses, after)| PassSpec {
            async_lane,
            accesses,
            after,
        });
    (
        proptest::collection::vec(resource, 1..=5),
        proptest::collection::vec(pass, 1..=8),
    )
        .prop_map(|(resources, passes)| Recipe { resources, passes })
}

/// What the builder knows about a built graph, for the assertions.
struct Built {
    graph: FrameGraph<'static>,
    /// Per resource: whether its contents may be discarded at frame start.
    discardable: Vec<bool>,
}

#[derive(Clone, Copy)]
enum Handle {
    Image(ImageHandle),
    Buffer(BufferHandle),
}

/// A subresource rectangle a pass already uses: (resource, mip range,
/// layer range, layout).
type Used = (usize, (u32, u32), (u32, u32), L);

/// The buffer counterpart of an image access (sampling becomes uniform reads).
fn for_buffer(a: Access) -> Access {
    match a {
        Access::ComputeSampledRead => Access::ComputeUniformRead,
        Access::FragmentSampledRead => Access::FragmentUniformRead,
        Access::ColorAttachmentWrite => Access::ComputeStorageReadWrite,
        other => other,
    }
}

/// Builds the graph a recipe describes. Accesses that would be invalid (a
/// read of contents nothing wrote, one subresource in two layouts in one
/// pass) are turned into writes or dropped, so every built graph is valid.
fn build(r: &Recipe, two_families: bool) -> Built {
    let family = |f: u8| match f {
        0 => 0,
        1 if two_families => 1,
        1 => 0,
        _ => IGNORED,
    };
    let export_family = |f: u8| match f {
        0 => None,
        1 => Some(0),
        2 => Some(family(1)),
        3 => Some(7),
        _ => Some(IGNORED),
    };
    let mut g = FrameGraph::new();
    let mut handles = Vec::new();
    let mut defined: Vec<Vec<bool>> = Vec::new();
    let mut discardable = Vec::new();
    for (i, spec) in r.resources.iter().enumerate() {
        let d = ImageDesc::new_2d(16, 16, COLOR)
            .with_mips(spec.mips)
            .with_layers(spec.layers);
        let n = (spec.mips * spec.layers) as usize;
        let bd = BufferDesc { size: 256 };
        let adapt = |a: Access| if spec.buffer { for_buffer(a) } else { a };
        match &spec.import {
            Some(imp) => {
                let current = adapt(IMPORT_STATES[imp.current]);
                // The compute family cannot have run a graphics access
                // (compile refuses that claim; a test below shows it).
                let on_compute = family(imp.family) == 1 && current.needs_graphics_queue();
                let import_family = if on_compute { 0 } else { family(imp.family) };
                let name = format!("import{i}");
                let h = if spec.buffer {
                    Handle::Buffer(g.import_buffer(
                        &name,
                        ImportedBuffer {
                            buffer: vk::Buffer::null(),
                            desc: bd,
                            usage: B::STORAGE_BUFFER
                                | B::UNIFORM_BUFFER
                                | B::TRANSFER_SRC
                                | B::TRANSFER_DST,
                            current,
                            queue_family: import_family,
                        },
                    ))
                } else {
                    Handle::Image(
                        g.import_image(&name, imported(d, every_usage(), current, import_family)),
                    )
                };
                if let Some((state, fam)) = imp.export {
                    let state = ExportState {
                        access: adapt(EXPORT_STATES[state]),
                        queue_family: export_family(fam),
                    };
                    match h {
                        Handle::Image(h) => g.export_image(h, state),
                        Handle::Buffer(h) => g.export_buffer(h, state),
                    }
                }
                handles.push(h);
                let n = if spec.buffer { 1 } else { n };
                defined.push(vec![current != Access::Nothing; n]);
                discardable.push(current == Access::Nothing);
            }
            None => {
                let name = format!("transient{i}");
                if spec.buffer {
                    handles.push(Handle::Buffer(g.create_buffer(&name, bd)));
                    defined.push(vec![false]);
                } else {
                    let h = g.create_image(&name, d);
                    if spec.concurrent {
                        g.share_concurrently(h);
                    }
                    handles.push(Handle::Image(h));
                    defined.push(vec![false; n]);
                }
                discardable.push(true);
            }
        }
    }
    let mut ids = Vec::new();
    for (pi, p) in r.passes.iter().enumerate() {
        let mut b = g.add_pass(&format!("p{pi}"), if p.async_lane { ASYNC } else { GFX });
        ids.push(b.id());
        for &a in &p.after {
            if pi > 0 {
                b.after(ids[a % pi]);
            }
        }
        let mut used: Vec<Used> = Vec::new();
        for a in &p.accesses {
            let ri = a.resource % r.resources.len();
            let spec = &r.resources[ri];
            let (range, mips, layers) = if a.whole || spec.buffer {
                (Subresources::ALL, (0, spec.mips), (0, spec.layers))
            } else {
                let m0 = a.mips.0 % spec.mips;
                let mc = 1 + a.mips.1 % (spec.mips - m0);
                let l0 = a.layers.0 % spec.layers;
                let lc = 1 + a.layers.1 % (spec.layers - l0);
                (
                    Subresources {
                        base_mip: m0,
                        mip_count: mc,
                        base_layer: l0,
                        layer_count: lc,
                    },
                    (m0, m0 + mc),
                    (l0, l0 + lc),
                )
            };
            let subs: Vec<usize> = if spec.buffer {
                vec![0]
            } else {
                (mips.0..mips.1)
                    .flat_map(|m| (layers.0..layers.1).map(move |l| (m * spec.layers + l) as usize))
                    .collect()
            };
            let kinds = if p.async_lane { 4 } else { PASS_ACCESSES.len() };
            let mut access = PASS_ACCESSES[a.access % kinds];
            if !access.writes() && subs.iter().any(|&s| !defined[ri][s]) {
                access = Access::ComputeStorageWrite;
            }
            let layout = access.info().layout;
            let overlaps = |u: &Used| {
                u.0 == ri
                    && u.1 .0 < mips.1
                    && mips.0 < u.1 .1
                    && u.2 .0 < layers.1
                    && layers.0 < u.2 .1
            };
            // Buffers have no layout: any accesses may share one.
            if !spec.buffer && used.iter().any(|u| overlaps(u) && u.3 != layout) {
                continue;
            }
            used.push((ri, mips, layers, layout));
            if access.writes() {
                for &s in &subs {
                    defined[ri][s] = true;
                }
            }
            handles[ri] = match (handles[ri], access.writes()) {
                (Handle::Image(h), true) => Handle::Image(b.write_range(h, access, range)),
                (Handle::Image(h), false) => {
                    b.read_range(h, access, range);
                    Handle::Image(h)
                }
                (Handle::Buffer(h), true) => Handle::Buffer(b.write_buffer(h, for_buffer(access))),
                (Handle::Buffer(h), false) => {
                    b.read_buffer(h, for_buffer(access));
                    Handle::Buffer(h)
                }
            };
        }
    }
    Built {
        graph: g,
        discardable,
    }
}

/// The three setups every random graph must compile for.
const SETUPS: [(QueueSetup, LaneMode, bool); 3] = [
    (ONE_FAMILY, LaneMode::Single, false),
    (ONE_FAMILY, LaneMode::Split, false),
    (TWO_FAMILIES, LaneMode::Auto, true),
];

/// A copy of `plan` without the barrier at `n` in `barriers_in_order`.
fn without_barrier(plan: &Plan, n: usize) -> Plan {
    let mut out = plan.clone();
    let mut k = 0;
    for s in 0..out.submissions.len() {
        for pi in out.submissions[s].passes.clone() {
            let len = out.passes[pi].barriers.len();
            if n < k + len {
                out.passes[pi].barriers.remove(n - k);
                return out;
            }
            k += len;
        }
        let len = out.submissions[s].end_barriers.len();
        if n < k + len {
            out.submissions[s].end_barriers.remove(n - k);
            return out;
        }
        k += len;
    }
    panic!("no barrier {n}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn random_graphs_compile_to_sound_plans(r in recipe()) {
        for (queues, mode, two) in SETUPS {
            let Built { graph, discardable } = build(&r, two);
            let plan = match graph.compile(&queues, mode) {
                Ok(p) => p,
                Err(e) => return Err(TestCaseError::fail(format!("{mode:?} two={two}: {e}"))),
            };
            let problems = check_plan(&graph, &plan);
            prop_assert!(problems.is_empty(), "{:?} two={}:\n{}\n{}", mode, two, problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("\n"), plan);
            prop_assert_eq!(plan.passes.len(), r.passes.len());

            for (_, b) in barriers_in_order(&plan) {
                if let BarrierTarget::Image { old_layout, .. } = b.target {
                    prop_assert!(
                        old_layout != L::UNDEFINED || discardable[b.resource as usize],
                        "{:?}: defined contents discarded by {:?}\n{}", mode, b, plan
                    );
                }
                if !two && b.is_ownership_transfer() {
                    // Only an export to a family outside the plan moves.
                    prop_assert_eq!((b.src_family, b.dst_family), (0, 7), "{:?}\n{}", b, plan);
                }
            }
            for t in &plan.transients {
                let fams = concurrent_families(t);
                prop_assert!(fams.is_empty() || (two && fams == [0, 1]), "{:?}", t);
                if !fams.is_empty() {
                    prop_assert!(plan.all_barriers().all(|b| b.resource != t.resource() || !b.is_ownership_transfer()));
                }
            }
            // Every layout transition and ownership transfer is load-bearing.
            let all = barriers_in_order(&plan);
            for (n, (_, b)) in all.iter().enumerate() {
                if b.is_layout_transition() || b.is_ownership_transfer() {
                    let cut = without_barrier(&plan, n);
                    prop_assert!(
                        !check_plan(&graph, &cut).is_empty(),
                        "{:?}: removing {:?} went unnoticed\n{}", mode, b, plan
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// 6. Text
// ---------------------------------------------------------------------------

#[test]
fn plans_print_every_pass_under_its_lane() {
    let (g, _) = two_family_graph();
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    let text = plan.to_string();
    assert!(text.starts_with("plan: 2 lane(s), 2 pass(es)"), "{text}");
    assert!(text.contains("lane 0: Graphics, family 0"), "{text}");
    assert!(text.contains("lane 1: AsyncCompute, family 1"), "{text}");
    assert!(text.contains("family 0 -> 1"), "{text}");
    assert!(text.contains("family 1 -> 0"), "{text}");
    assert!(text.contains("transient image 'ao'"), "{text}");
    let mut lane = None;
    let mut found = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("submission ") {
            let l = rest.split("on lane ").nth(1).expect("lane in header");
            lane = Some(
                l.split(',')
                    .next()
                    .unwrap()
                    .trim()
                    .parse::<usize>()
                    .unwrap(),
            );
        } else if let Some(rest) = line.strip_prefix("pass '") {
            let name = rest.split('\'').next().unwrap();
            found.push((name.to_owned(), lane.expect("pass before any submission")));
        }
    }
    let want: Vec<(String, usize)> = plan
        .passes
        .iter()
        .map(|p| (p.name.clone(), p.lane))
        .collect();
    found.sort();
    let mut want_sorted = want.clone();
    want_sorted.sort();
    assert_eq!(found, want_sorted, "{text}");
    assert!(want.contains(&("ao".to_owned(), 1)) && want.contains(&("compose".to_owned(), 0)));

    let (g, _) = ping_pong_graph(false);
    let text = compile(&g, ONE_FAMILY, LaneMode::Split).to_string();
    assert!(
        text.contains("lane 1: AsyncCompute, family 0, same queue as lane 0"),
        "{text}"
    );
    for name in ["g1", "c1", "g2", "c2"] {
        assert!(text.contains(&format!("pass '{name}'")), "{text}");
    }
}

/// Every access a pass can declare, the attachment and host ones included,
/// so declarations that do not fit the resource are exercised too.
const ANY_ACCESS: [Access; 12] = [
    Access::Nothing,
    Access::ComputeSampledRead,
    Access::ComputeStorageRead,
    Access::ComputeStorageWrite,
    Access::ComputeStorageReadWrite,
    Access::FragmentSampledRead,
    Access::ColorAttachmentWrite,
    Access::DepthAttachmentWrite,
    Access::TransferSrc,
    Access::TransferDst,
    Access::General,
    Access::Present,
];

/// One use in a pass: handle pick, access index, write, (base mip, mip
/// count, base layer, layer count).
type HostileUse = (usize, usize, bool, (u32, u32, u32, u32));

/// One step of a hostile declaration sequence. Handle picks index a pool
/// that holds every version ever returned plus handles of another graph,
/// so stale and foreign handles come up often.
#[derive(Debug, Clone)]
enum HostileOp {
    Create {
        extent: (u32, u32),
        mips: u32,
        layers: u32,
        format: usize,
    },
    Import {
        usage: u32,
        current: usize,
        family: u32,
    },
    Pass {
        async_lane: bool,
        uses: Vec<HostileUse>,
        after: Option<usize>,
    },
    Export {
        pick: usize,
        access: usize,
        family: Option<u32>,
    },
    Share(usize),
}

fn hostile_ops() -> impl Strategy<Value = Vec<HostileOp>> {
    // Mostly plausible values, so that many graphs compile and reach the
    // checker, with zero extents, missing mips and odd ranges mixed in.
    let count = prop_oneof![4 => Just(u32::MAX), 1 => 0u32..4];
    let base = prop_oneof![4 => Just(0u32), 1 => 0u32..5];
    let range = (base.clone(), count.clone(), base, count);
    let size = prop_oneof![40 => 1u32..3, 1 => Just(0u32)];
    let family = prop_oneof![20 => Just(0u32), 1 => Just(1), 1 => Just(9), 1 => Just(IGNORED)];
    let create = (
        (size.clone(), size),
        prop_oneof![20 => 1u32..3, 1 => 0u32..7],
        prop_oneof![20 => Just(1u32), 1 => 0u32..3],
        prop_oneof![6 => Just(0usize), 1 => 0usize..3],
    )
        .prop_map(|(extent, mips, layers, format)| HostileOp::Create {
            extent,
            mips,
            layers,
            format,
        });
    let import = (
        prop_oneof![3 => Just(u32::MAX), 1 => any::<u32>()],
        prop_oneof![3 => 0usize..3, 1 => 0..ANY_ACCESS.len()],
        family,
    )
        .prop_map(|(usage, current, family)| HostileOp::Import {
            usage,
            current,
            family,
        });
    let access = prop_oneof![6 => 1usize..5, 1 => 0..ANY_ACCESS.len()];
    let pass = (
        any::<bool>(),
        proptest::collection::vec((0usize..64, access, any::<bool>(), range), 0..5),
        proptest::option::of(0usize..16),
    )
        .prop_map(|(async_lane, uses, after)| HostileOp::Pass {
            async_lane,
            uses,
            after,
        });
    let export = (
        0usize..64,
        0..ANY_ACCESS.len(),
        proptest::option::of(prop_oneof![Just(0u32), Just(1), Just(IGNORED)]),
    )
        .prop_map(|(pick, access, family)| HostileOp::Export {
            pick,
            access,
            family,
        });
    let first = create.clone();
    let op = prop_oneof![
        3 => create,
        3 => import,
        4 => pass,
        1 => export,
        1 => (0usize..64).prop_map(HostileOp::Share),
    ];
    // A graph that starts with a resource of its own, so that not every
    // sequence fails on its first use.
    (first, proptest::collection::vec(op, 0..13)).prop_map(|(first, mut rest)| {
        rest.insert(0, first);
        rest
    })
}

/// `hostile` false tames every choice into a valid declaration (the
/// checker then sees many real plans); true keeps each as generated.
fn hostile_graph(hostile: bool, ops: &[HostileOp]) -> FrameGraph<'static> {
    const FORMATS: [vk::Format; 3] = [COLOR, vk::Format::D32_SFLOAT, vk::Format::R8G8B8A8_UNORM];
    let mut other = FrameGraph::new();
    let mut pool = vec![
        other.create_image("foreign", ImageDesc::new_2d(4, 4, COLOR)),
        other.import_image(
            "foreign import",
            imported(
                ImageDesc::new_2d(4, 4, COLOR),
                every_usage(),
                Access::Nothing,
                0,
            ),
        ),
    ];
    let mut g = FrameGraph::new();
    let mut passes = Vec::new();
    // The newest version of each local resource, by resource index.
    let mut newest: Vec<ImageHandle> = Vec::new();
    // Resources whose contents are defined (imported, or written by a pass).
    let mut defined = std::collections::HashSet::new();
    // Resources imported into `g` (the only ones a tame export may name).
    let mut imports = std::collections::HashSet::new();
    for (n, op) in ops.iter().enumerate() {
        let pick = |pool: &Vec<ImageHandle>, newest: &Vec<ImageHandle>, i: usize| {
            if (!hostile || i % 16 != 0) && !newest.is_empty() {
                newest[i % newest.len()]
            } else {
                pool[i % pool.len()]
            }
        };
        match op {
            HostileOp::Create {
                extent,
                mips,
                layers,
                format,
            } => {
                let (extent, mips, layers, format) = if hostile {
                    (*extent, *mips, *layers, *format)
                } else {
                    (
                        (extent.0.max(1), extent.1.max(1)),
                        (*mips).clamp(1, 2),
                        1,
                        0,
                    )
                };
                let d = ImageDesc::new_2d(extent.0 * 4, extent.1 * 4, FORMATS[format])
                    .with_mips(mips)
                    .with_layers(layers);
                let h = g.create_image(&format!("t{n}"), d);
                pool.push(h);
                newest.push(h);
            }
            HostileOp::Import {
                usage,
                current,
                family,
            } => {
                let d = ImageDesc::new_2d(8, 8, COLOR).with_mips(2);
                let i = if hostile {
                    imported(d, U::from_raw(*usage), ANY_ACCESS[*current], *family)
                } else {
                    imported(d, every_usage(), ANY_ACCESS[*current % 3], 0)
                };
                let h = g.import_image(&format!("i{n}"), i);
                defined.insert(h.index());
                imports.insert(h.index());
                pool.push(h);
                newest.push(h);
            }
            HostileOp::Pass {
                async_lane,
                uses,
                after,
            } => {
                let mut p = g.add_pass(&format!("p{n}"), if *async_lane { ASYNC } else { GFX });
                if let Some(a) = after {
                    // Itself, or an earlier pass.
                    if passes.is_empty() || (hostile && *a == 0) {
                        if hostile {
                            let id = p.id();
                            p.after(id);
                        }
                    } else {
                        p.after(passes[*a % passes.len()]);
                    }
                }
                passes.push(p.id());
                let mut used = std::collections::HashSet::new();
                for &(h, access, write, (base_mip, mip_count, base_layer, layer_count)) in uses {
                    let h = pick(&pool, &newest, h);
                    if !hostile && !used.insert(h.index()) {
                        continue;
                    }
                    let undefined = !hostile && !defined.contains(&h.index());
                    let write = write || undefined;
                    // Most uses take an access of the right kind for the call;
                    // the first use of a transient writes without reading.
                    let tamed = match (hostile, undefined) {
                        (true, _) => access,
                        (false, true) => 1,
                        (false, false) => 1 + access % 4,
                    };
                    let access = match (tamed, write) {
                        (1..=4, true) => [3, 4, 6, 9][tamed - 1],
                        (1..=4, false) => [1, 2, 5, 8][tamed - 1],
                        _ => tamed,
                    };
                    let range = if hostile {
                        Subresources {
                            base_mip,
                            mip_count,
                            base_layer,
                            layer_count,
                        }
                    } else {
                        Subresources::ALL
                    };
                    if write {
                        let v = p.write_range(h, ANY_ACCESS[access], range);
                        defined.insert(v.index());
                        pool.push(v);
                        if let Some(slot) = newest.iter_mut().find(|o| o.index() == v.index()) {
                            *slot = v;
                        }
                    } else {
                        p.read_range(h, ANY_ACCESS[access], range);
                    }
                }
            }
            HostileOp::Export {
                pick: i,
                access,
                family,
            } => {
                let h = pick(&pool, &newest, *i);
                let imported = imports.contains(&h.index());
                if hostile {
                    let state = ExportState {
                        access: ANY_ACCESS[*access],
                        queue_family: *family,
                    };
                    g.export_image(h, state);
                } else if imported {
                    let state = ExportState {
                        access: EXPORT_STATES[*access % EXPORT_STATES.len()],
                        queue_family: family.map(|_| 0),
                    };
                    g.export_image(h, state);
                }
            }
            HostileOp::Share(i) => {
                if hostile {
                    let h = pick(&pool, &newest, *i);
                    g.share_concurrently(h);
                }
            }
        }
    }
    g
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Whatever is declared, compile answers Ok or a GraphError (a panic
    /// fails the case), and every plan it accepts passes the replay checker.
    #[test]
    fn hostile_declarations_never_panic_and_accepted_plans_are_sound(hostile in any::<bool>(), ops in hostile_ops()) {
        let graph = hostile_graph(hostile, &ops);
        for (queues, mode, _) in SETUPS {
            if let Ok(plan) = graph.compile(&queues, mode) {
                let problems = check_plan(&graph, &plan);
                prop_assert!(problems.is_empty(), "{:?}:\n{}\n{}", mode, problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("\n"), plan);
            }
        }
    }
}

/// The hostile sequences must reach the checker often, or the property
/// above would hold vacuously. Runs after it in the same binary only by
/// chance, so it runs its own sample.
#[test]
fn hostile_declarations_often_compile() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = hostile_ops();
    let (mut tame_with_passes, mut hostile_refused) = (0, 0);
    for _ in 0..500 {
        let ops = strategy.new_tree(&mut runner).unwrap().current();
        let has_pass = ops
            .iter()
            .any(|o| matches!(o, HostileOp::Pass { uses, .. } if !uses.is_empty()));
        let tame = hostile_graph(false, &ops).compile(&ONE_FAMILY, LaneMode::Single);
        if has_pass && tame.as_ref().is_ok_and(|p| !p.passes.is_empty()) {
            tame_with_passes += 1;
        }
        hostile_refused += usize::from(
            hostile_graph(true, &ops)
                .compile(&ONE_FAMILY, LaneMode::Single)
                .is_err(),
        );
    }
    assert!(
        tame_with_passes >= 200 && hostile_refused >= 200,
        "of 500: {tame_with_passes} tame plans with passes, {hostile_refused} hostile graphs refused"
    );
}
