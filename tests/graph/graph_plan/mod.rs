//! Device-free tests of the frame graph: the access table, compiled plans
//! (barriers, lanes, semaphores, ownership transfers, transients), the
//! errors `compile` reports, and a property test that replays random graphs
//! through the independent checker. Plans are plain data, so none of this
//! needs a Vulkan device; imported handles are `vk::Image::null()`.

mod access_table;
mod checker;
mod errors;
mod memory;
mod one_family;
mod text;
mod two_families;

#[allow(unused_imports)]
use access_table::*;
#[allow(unused_imports)]
use checker::*;
#[allow(unused_imports)]
use errors::*;
#[allow(unused_imports)]
use one_family::*;
#[allow(unused_imports)]
use text::*;
#[allow(unused_imports)]
use two_families::*;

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
/// A one-mip image "i" with every usage, imported sampled on `family`.
fn sampled_import(g: &mut FrameGraph<'_>, family: u32) -> ImageHandle {
    g.import_image(
        "i",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, family),
    )
}

/// An image imported sampled on family 1, written by pass "write" on the
/// async lane and exported in `access` to `family`.
fn written_on_async_and_exported(
    access: Access,
    family: Option<u32>,
) -> (FrameGraph<'static>, ImageHandle) {
    let mut g = FrameGraph::new();
    let i = sampled_import(&mut g, 1);
    let i = write_pass(&mut g, "write", ASYNC, i, Access::ComputeStorageWrite);
    g.export_image(
        i,
        ExportState {
            access,
            queue_family: family,
        },
    );
    (g, i)
}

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
            range: r,
            old_layout,
            new_layout,
        } => (
            r.base_mip,
            r.mip_count,
            r.base_layer,
            r.layer_count,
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
