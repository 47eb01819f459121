//! Turning declarations into a [`Plan`] without a device.
//!
//! The compiler simulates the frame once: it orders the passes, assigns them
//! to lanes and submissions, and walks every subresource's state (layout,
//! owner family, last write, readers since, which stages already see the
//! write) to emit exactly the barriers, semaphore waits and ownership
//! transfers the accesses need.

use super::builder::{AccessDecl, FrameGraph, PassId};
use super::plan::{Barrier, BarrierTarget, Lane, Plan, PlannedPass, Submission, Transient, Wait};
use super::resource::{Origin, ResourceDecl, ResourceKind};
use crate::base::COMPUTE_QUEUE_STAGES;
use crate::base::{is_depth_format, is_storage_format};
use crate::base::{Access, AccessInfo, QueueClass, QueueSetup, Subresources};
use crate::error::GraphError;
use ash::vk;
use std::collections::btree_map::Entry;
use std::collections::{BTreeMap, BTreeSet};

/// How passes are spread over queues.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LaneMode {
    /// Two lanes when the device has a separate compute queue, else one.
    #[default]
    Auto,
    /// Everything in one submission on the graphics queue.
    Single,
    /// Two lanes, submitted separately and joined by semaphores, even when
    /// both lanes are the same `VkQueue` (exercises the async path anywhere).
    Split,
}

impl std::str::FromStr for LaneMode {
    type Err = crate::error::Error;
    fn from_str(s: &str) -> crate::error::Result<Self> {
        match s {
            "auto" => Ok(LaneMode::Auto),
            "single" => Ok(LaneMode::Single),
            "split" => Ok(LaneMode::Split),
            other => Err(crate::error::Error::InvalidInput {
                what: "lane mode",
                problem: format!("'{other}' is not one of auto, single, split"),
            }),
        }
    }
}

impl QueueSetup {
    /// The lanes a mode gives on this setup.
    pub fn lanes(&self, mode: LaneMode) -> Vec<Lane> {
        let graphics = Lane {
            class: QueueClass::Graphics,
            family: self.graphics_family,
            same_queue_as_graphics: true,
        };
        let separate = |family| Lane {
            class: QueueClass::AsyncCompute,
            family,
            same_queue_as_graphics: false,
        };
        match (mode, self.compute_family) {
            (LaneMode::Single, _) | (LaneMode::Auto, None) => vec![graphics],
            (LaneMode::Auto | LaneMode::Split, Some(f)) => vec![graphics, separate(f)],
            (LaneMode::Split, None) => vec![
                graphics,
                Lane {
                    class: QueueClass::AsyncCompute,
                    family: self.graphics_family,
                    same_queue_as_graphics: true,
                },
            ],
        }
    }
}

/// A point in the frame where a subresource was touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Touch {
    lane: usize,
    /// Submission index; `None` for the caller's use before the frame.
    submission: Option<usize>,
    stage: vk::PipelineStageFlags2,
    access: vk::AccessFlags2,
}

#[derive(Debug, Clone)]
struct SubState {
    layout: vk::ImageLayout,
    /// Owning family; `None` when ownership does not matter (undefined
    /// contents or CONCURRENT sharing).
    owner: Option<u32>,
    defined: bool,
    write: Option<Touch>,
    reads: Vec<Touch>,
    /// Stages / accesses on `write.lane` that already see the last write.
    visible_stage: vk::PipelineStageFlags2,
    visible_access: vk::AccessFlags2,
}

/// The barrier one subresource needs, before merging ranges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Sig {
    src_stage: vk::PipelineStageFlags2,
    src_access: vk::AccessFlags2,
    dst_stage: vk::PipelineStageFlags2,
    dst_access: vk::AccessFlags2,
    old_layout: vk::ImageLayout,
    new_layout: vk::ImageLayout,
    src_family: u32,
    dst_family: u32,
}

/// Per-subresource barriers waiting to be merged: (resource, mip, layer) -> sig.
#[derive(Default)]
struct PendingBarriers(BTreeMap<(u32, u32, u32), Sig>);

impl PendingBarriers {
    fn push(&mut self, resource: u32, mip: u32, layer: u32, sig: Sig) {
        self.0.insert((resource, mip, layer), sig);
    }

    /// Merges equal neighbouring subresources into ranges: first runs of
    /// layers within a mip, then equal runs across consecutive mips.
    fn finish(self, resources: &[ResourceDecl]) -> Vec<Barrier> {
        let mut by_resource: BTreeMap<u32, Vec<(u32, u32, Sig)>> = BTreeMap::new();
        for ((r, m, l), s) in self.0 {
            by_resource.entry(r).or_default().push((m, l, s));
        }
        let mut out = Vec::new();
        for (r, subs) in by_resource {
            let is_image = matches!(resources[r as usize].kind, ResourceKind::Image(_));
            // (mip, layer_start, layer_end, sig)
            let mut rows: Vec<(u32, u32, u32, Sig)> = Vec::new();
            for (m, l, s) in subs {
                match rows.last_mut() {
                    Some(last) if last.0 == m && last.2 == l && last.3 == s => last.2 = l + 1,
                    _ => rows.push((m, l, l + 1, s)),
                }
            }
            // (mip_start, mip_end, layer_start, layer_end, sig)
            let mut rects: Vec<(u32, u32, u32, u32, Sig)> = Vec::new();
            for (m, l0, l1, s) in rows {
                match rects
                    .iter_mut()
                    .rev()
                    .find(|q| q.1 == m && q.2 == l0 && q.3 == l1 && q.4 == s)
                {
                    Some(q) => q.1 = m + 1,
                    None => rects.push((m, m + 1, l0, l1, s)),
                }
            }
            for (m0, m1, l0, l1, s) in rects {
                out.push(Barrier {
                    resource: r,
                    target: if is_image {
                        BarrierTarget::Image {
                            range: Subresources {
                                base_mip: m0,
                                mip_count: m1 - m0,
                                base_layer: l0,
                                layer_count: l1 - l0,
                            },
                            old_layout: s.old_layout,
                            new_layout: s.new_layout,
                        }
                    } else {
                        BarrierTarget::Buffer
                    },
                    src_stage: s.src_stage,
                    src_access: s.src_access,
                    dst_stage: s.dst_stage,
                    dst_access: s.dst_access,
                    src_family: s.src_family,
                    dst_family: s.dst_family,
                });
            }
        }
        out
    }
}

/// Everything a subresource access produced.
struct Outcome {
    barrier: Option<Sig>,
    release: Option<(ReleaseAt, Sig)>,
    waits: Vec<usize>,
}

/// Where an ownership release is recorded. The order matters: the latest
/// touch wins, and a lane's prologue comes before all its submissions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum ReleaseAt {
    /// Before the frame's first use, on the owning lane's prologue.
    Prologue(usize),
    Submission(usize),
}

mod memory;
mod schedule;
mod state;

const IGNORED: u32 = vk::QUEUE_FAMILY_IGNORED;

impl<'a> FrameGraph<'a> {
    /// Compiles the declarations into a plan for `queues` in `mode`.
    pub fn compile(&self, queues: &QueueSetup, mode: LaneMode) -> crate::error::Result<Plan> {
        let compiler = Compiler::new(self, queues, mode)?;
        super::bind::check_bindings(self)?;
        Ok(compiler.run()?)
    }
}

/// A barrier on the compute-only family whose other side is a graphics
/// stage (an export for a fragment shader, say) names ALL_COMMANDS there
/// instead: a superset the queue supports, ordered before the semaphore
/// that hands the image to the graphics queue.
fn fit_compute_queue(b: &mut Barrier) {
    let fit = |s: vk::PipelineStageFlags2| {
        if COMPUTE_QUEUE_STAGES.contains(s) {
            s
        } else {
            (s & COMPUTE_QUEUE_STAGES) | vk::PipelineStageFlags2::ALL_COMMANDS
        }
    };
    b.src_stage = fit(b.src_stage);
    b.dst_stage = fit(b.dst_stage);
}

struct Compiler<'g, 'a> {
    graph: &'g FrameGraph<'a>,
    lanes: Vec<Lane>,
    states: Vec<Vec<SubState>>,
}

impl<'g, 'a> Compiler<'g, 'a> {
    fn new(
        graph: &'g FrameGraph<'a>,
        queues: &QueueSetup,
        mode: LaneMode,
    ) -> Result<Self, GraphError> {
        if let Some(e) = graph.errors.first() {
            return Err(e.clone());
        }
        let lanes = queues.lanes(mode);
        let mut states = Vec::with_capacity(graph.resources.len());
        for r in &graph.resources {
            let initial = r.initial_access();
            // (Exports are checked where they are scheduled.)
            check_claimed_state(r, initial)?;
            let info = initial.info();
            let family = r.initial_family();
            if let Some(f) = family {
                if f != IGNORED && !lanes.iter().any(|l| l.family == f) {
                    return Err(GraphError::UnknownQueueFamily {
                        resource: r.name.clone(),
                        family: f,
                        graphics: queues.graphics_family,
                    });
                }
                // vkao's async family is compute-only: a graphics access there
                // is a wrong claim, and the release barrier built from it
                // would name stages that family cannot run.
                if f != IGNORED && f != queues.graphics_family && initial.needs_graphics_queue() {
                    return Err(GraphError::GraphicsAccessOnComputeFamily {
                        resource: r.name.clone(),
                        access: initial,
                        family: f,
                    });
                }
            }
            let defined = initial != Access::Nothing;
            let touch = Touch {
                lane: family
                    .and_then(|f| lanes.iter().position(|l| l.family == f))
                    .unwrap_or(0),
                submission: None,
                stage: info.stage,
                access: info.access,
            };
            let is_image = matches!(r.kind, ResourceKind::Image(_));
            let st = SubState {
                layout: if is_image {
                    info.layout
                } else {
                    vk::ImageLayout::UNDEFINED
                },
                owner: family.filter(|_| defined && !r.is_concurrent()),
                defined,
                write: (defined && info.writes).then_some(touch),
                reads: if defined && !info.writes {
                    vec![touch]
                } else {
                    Vec::new()
                },
                visible_stage: vk::PipelineStageFlags2::NONE,
                visible_access: vk::AccessFlags2::NONE,
            };
            states.push(vec![st; r.subresource_count()]);
        }
        Ok(Self {
            graph,
            lanes,
            states,
        })
    }

    fn lane_of(&self, queue: QueueClass) -> usize {
        match queue {
            QueueClass::Graphics => 0,
            QueueClass::AsyncCompute => self.lanes.len() - 1,
        }
    }

    fn validate_access(&self, pass: &str, lane: usize, a: &AccessDecl) -> Result<(), GraphError> {
        let r = &self.graph.resources[a.resource as usize];
        let info = a.access.info();
        let bad = |problem: &'static str| GraphError::BadAccess {
            pass: pass.to_owned(),
            resource: r.name.clone(),
            access: a.access,
            problem,
        };
        if self.lanes[lane].class == QueueClass::AsyncCompute && a.access.needs_graphics_queue() {
            return Err(bad("graphics-pipeline accesses cannot run on the async-compute lane; declare the pass on QueueClass::Graphics"));
        }
        match (&r.kind, &r.origin) {
            (ResourceKind::Image(d), origin) => {
                if a.access.needs_storage() && !is_storage_format(d.format) {
                    return Err(GraphError::FormatUsage {
                        pass: pass.to_owned(),
                        resource: r.name.clone(),
                        format: d.format,
                        access: a.access,
                        fix: "use a storage format such as R32_SFLOAT, R16_SFLOAT, R8_UNORM or R8G8B8A8_UNORM, or read it with ComputeSampledRead",
                    });
                }
                let depth_access = matches!(
                    a.access,
                    Access::DepthAttachmentWrite | Access::DepthAttachmentRead
                );
                if depth_access != is_depth_format(d.format)
                    && (depth_access || a.access == Access::ColorAttachmentWrite)
                {
                    return Err(GraphError::FormatUsage {
                        pass: pass.to_owned(),
                        resource: r.name.clone(),
                        format: d.format,
                        access: a.access,
                        fix: "depth attachments need a depth format and colour attachments a colour format",
                    });
                }
                if a.range.resolve(d).is_none() {
                    let end = |b: u32, c: u32| b.saturating_add(c);
                    return Err(GraphError::SubresourceOutOfRange {
                        pass: pass.to_owned(),
                        resource: r.name.clone(),
                        base_mip: a.range.base_mip,
                        end_mip: end(a.range.base_mip, a.range.mip_count),
                        base_layer: a.range.base_layer,
                        end_layer: end(a.range.base_layer, a.range.layer_count),
                        mips: d.mip_levels,
                        layers: d.array_layers,
                    });
                }
                if let Origin::ImportedImage(i) = origin {
                    if !i.usage.contains(info.image_usage) {
                        return Err(bad("the imported image lacks the usage flag this access needs; create it with that usage (see Access::info().image_usage)"));
                    }
                }
            }
            (ResourceKind::Buffer(_), Origin::ImportedBuffer(b)) => {
                if !b.usage.contains(info.buffer_usage) {
                    return Err(bad("the imported buffer lacks the usage flag this access needs; create it with that usage (see Access::info().buffer_usage)"));
                }
            }
            (ResourceKind::Buffer(_), _) => {}
        }
        Ok(())
    }
}

/// An import's claimed state before the frame against what the resource
/// was created for: a barrier from a layout the image's usage does not
/// allow is invalid Vulkan, which only the validation layer would
/// otherwise find.
fn check_claimed_state(r: &ResourceDecl, access: Access) -> Result<(), GraphError> {
    if access == Access::Nothing {
        return Ok(());
    }
    let info = access.info();
    let refuse = |missing: String| GraphError::ImportedStateUnsupported {
        resource: r.name.clone(),
        access,
        missing,
    };
    match &r.origin {
        Origin::ImportedImage(i) => {
            if !info.for_images {
                return Err(refuse("an image state (it is a buffer access)".into()));
            }
            let depth_access = matches!(
                access,
                Access::DepthAttachmentWrite | Access::DepthAttachmentRead
            );
            if depth_access && !is_depth_format(i.desc.format) {
                return Err(refuse(format!(
                    "a depth format ({:?} is not one)",
                    i.desc.format
                )));
            }
            let lacking = info.image_usage & !i.usage;
            if !lacking.is_empty() {
                return Err(refuse(format!("usage {lacking:?}")));
            }
        }
        Origin::ImportedBuffer(b) => {
            if !info.for_buffers {
                return Err(refuse("a buffer state (it is an image access)".into()));
            }
            let lacking = info.buffer_usage & !b.usage;
            if !lacking.is_empty() {
                return Err(refuse(format!("usage {lacking:?}")));
            }
        }
        Origin::Transient => {}
    }
    Ok(())
}

/// Two accesses of one subresource by one pass, as one (same layout).
fn merge_info(a: AccessInfo, b: AccessInfo) -> AccessInfo {
    AccessInfo {
        stage: a.stage | b.stage,
        access: a.access | b.access,
        layout: a.layout,
        image_usage: a.image_usage | b.image_usage,
        buffer_usage: a.buffer_usage | b.buffer_usage,
        writes: a.writes || b.writes,
        reads: a.reads || b.reads,
        for_images: a.for_images && b.for_images,
        for_buffers: a.for_buffers && b.for_buffers,
    }
}

fn add_wait(s: &mut Submission, on: usize) {
    if !s.waits.iter().any(|w| w.submission == on) {
        s.waits.push(Wait {
            submission: on,
            stage: vk::PipelineStageFlags2::ALL_COMMANDS,
        });
    }
}

/// Removes submissions with nothing to do (no passes, no barriers) except
/// the entry and exit joins of a multi-lane plan, and renumbers waits.
fn drop_empty(subs: Vec<Submission>, multi: bool) -> Vec<Submission> {
    let last = subs.len().saturating_sub(1);
    let keep: Vec<bool> = subs
        .iter()
        .enumerate()
        .map(|(i, s)| {
            // The entry always stays; the exit too when there are lanes.
            !s.passes.is_empty() || !s.end_barriers.is_empty() || i == 0 || (multi && i == last)
        })
        .collect();
    let mut remap = vec![usize::MAX; subs.len()];
    let mut n = 0;
    for (i, &k) in keep.iter().enumerate() {
        if k {
            remap[i] = n;
            n += 1;
        }
    }
    // A dropped submission's own waits pass on to whoever waited on it.
    let inherited: Vec<Vec<usize>> = subs
        .iter()
        .map(|s| s.waits.iter().map(|w| w.submission).collect())
        .collect();
    let resolve = |mut targets: Vec<usize>| {
        let mut out = BTreeSet::new();
        while let Some(t) = targets.pop() {
            if keep[t] {
                out.insert(remap[t]);
            } else {
                targets.extend(inherited[t].iter().copied());
            }
        }
        out
    };
    subs.into_iter()
        .enumerate()
        .filter(|(i, _)| keep[*i])
        .map(|(i, mut s)| {
            let own = remap[i];
            let waits = resolve(s.waits.iter().map(|w| w.submission).collect());
            s.waits = waits
                .into_iter()
                .filter(|&w| w != own)
                .map(|w| Wait {
                    submission: w,
                    stage: vk::PipelineStageFlags2::ALL_COMMANDS,
                })
                .collect();
            s
        })
        .collect()
}
