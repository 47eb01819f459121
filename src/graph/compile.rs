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
use crate::base::{Access, AccessInfo, QueueClass, QueueSetup};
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
    type Err = crate::Error;
    fn from_str(s: &str) -> crate::Result<Self> {
        match s {
            "auto" => Ok(LaneMode::Auto),
            "single" => Ok(LaneMode::Single),
            "split" => Ok(LaneMode::Split),
            other => Err(crate::Error::InvalidInput {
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
                            base_mip: m0,
                            mip_count: m1 - m0,
                            base_layer: l0,
                            layer_count: l1 - l0,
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

const IGNORED: u32 = vk::QUEUE_FAMILY_IGNORED;

impl<'a> FrameGraph<'a> {
    /// Compiles the declarations into a plan for `queues` in `mode`.
    pub fn compile(&self, queues: &QueueSetup, mode: LaneMode) -> crate::Result<Plan> {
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

    /// Dependency-respecting order: declaration order, moved only where an
    /// explicit `after` demands it. Errors on cycles.
    fn order(&self) -> Result<Vec<usize>, GraphError> {
        let n = self.graph.passes.len();
        let mut edges: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
        // writer of each (resource, version) and readers of it
        let mut writer: BTreeMap<(u32, u32), usize> = BTreeMap::new();
        let mut readers: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
        for (p, pass) in self.graph.passes.iter().enumerate() {
            for a in &pass.accesses {
                let key = (a.resource, a.version);
                let r = &self.graph.resources[a.resource as usize];
                let initial_defined = r.initial_access() != Access::Nothing;
                if a.access.info().reads && a.version == 0 && !initial_defined && !a.access.writes()
                {
                    return Err(GraphError::ReadBeforeWrite {
                        pass: pass.name.clone(),
                        resource: r.name.clone(),
                    });
                }
                if let Some(&w) = writer.get(&key) {
                    if w != p {
                        edges[w].insert(p);
                    }
                }
                if a.access.writes() {
                    for &rd in readers.get(&key).into_iter().flatten() {
                        if rd != p {
                            edges[rd].insert(p);
                        }
                    }
                    writer.insert((a.resource, a.version + 1), p);
                } else {
                    readers.entry(key).or_default().push(p);
                }
            }
            for &PassId(before) in &pass.after {
                if before >= n {
                    return Err(GraphError::Cycle(format!(
                        "pass '{}' is after an unknown pass #{before}",
                        pass.name
                    )));
                }
                edges[before].insert(p);
            }
        }
        let mut indegree = vec![0usize; n];
        for e in &edges {
            for &t in e {
                indegree[t] += 1;
            }
        }
        let mut ready: BTreeSet<usize> = (0..n).filter(|&i| indegree[i] == 0).collect();
        let mut order = Vec::with_capacity(n);
        while let Some(&p) = ready.iter().next() {
            ready.remove(&p);
            order.push(p);
            for &t in &edges[p] {
                indegree[t] -= 1;
                if indegree[t] == 0 {
                    ready.insert(t);
                }
            }
        }
        if order.len() < n {
            let stuck: Vec<&str> = (0..n)
                .filter(|&i| indegree[i] > 0)
                .map(|i| self.graph.passes[i].name.as_str())
                .collect();
            return Err(GraphError::Cycle(stuck.join(" -> ")));
        }
        Ok(order)
    }

    fn run(mut self) -> Result<Plan, GraphError> {
        for p in &self.graph.passes {
            let lane = self.lane_of(p.queue);
            for a in &p.accesses {
                self.validate_access(&p.name, lane, a)?;
            }
        }
        for r in &self.graph.resources {
            let Some(export) = r.export else { continue };
            let bad = |problem| GraphError::BadAccess {
                pass: "export".into(),
                resource: r.name.clone(),
                access: export.access,
                problem,
            };
            if !r.is_imported() {
                return Err(bad("only imported resources can be exported; import an image of your own to receive the result"));
            }
            if export.access == Access::Nothing {
                return Err(bad("Nothing is no state to leave an image in (its layout would be UNDEFINED); export to the access its next user makes, or do not export it"));
            }
            if let Origin::ImportedImage(i) = &r.origin {
                if !i.usage.contains(export.access.info().image_usage) {
                    return Err(bad("the imported image lacks the usage flag its export state's layout needs; create it with that usage or export to another access"));
                }
            }
        }
        let order = self.order()?;
        let multi = self.lanes.len() > 1;

        // Submission list: [entry (lane 0), prologue (lane 1)]? runs... [exports (lane 1), exit (lane 0)]?
        let mut subs: Vec<Submission> = vec![Submission {
            lane: 0,
            ..Default::default()
        }];
        if multi {
            subs.push(Submission {
                lane: 1,
                waits: vec![Wait {
                    submission: 0,
                    stage: vk::PipelineStageFlags2::ALL_COMMANDS,
                }],
                ..Default::default()
            });
        }
        let first_run = subs.len();
        let mut passes: Vec<PlannedPass> = Vec::with_capacity(order.len());
        let mut releases: Vec<(ReleaseAt, u32, u32, u32, Sig)> = Vec::new();
        let mut concurrent_users: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();

        for &decl in &order {
            let pd = &self.graph.passes[decl];
            let lane = self.lane_of(pd.queue);
            let current = subs.len() - 1;
            let open = if multi {
                current >= first_run && subs[current].lane == lane
            } else {
                true
            };
            let sub = if open {
                current
            } else {
                subs.push(Submission {
                    lane,
                    ..Default::default()
                });
                subs.len() - 1
            };
            // A pass's accesses happen together: one effective access per
            // subresource, so two declarations of one subresource neither
            // overwrite each other's barrier nor order the pass after itself.
            let mut combined: BTreeMap<(u32, usize), (u32, u32, AccessInfo)> = BTreeMap::new();
            for a in &pd.accesses {
                let r = &self.graph.resources[a.resource as usize];
                concurrent_users
                    .entry(a.resource)
                    .or_default()
                    .insert(self.lanes[lane].family);
                let (m0, m1, l0, l1) = match r.image_desc() {
                    Some(d) => a.range.resolve(d).unwrap_or((0, 1, 0, 1)),
                    None => (0, 1, 0, 1),
                };
                let layers = r.image_desc().map(|d| d.array_layers).unwrap_or(1);
                let info = a.access.info();
                for m in m0..m1 {
                    for l in l0..l1 {
                        let idx = (m * layers + l) as usize;
                        match combined.entry((a.resource, idx)) {
                            Entry::Vacant(e) => {
                                e.insert((m, l, info));
                            }
                            Entry::Occupied(mut e) => {
                                let c = &mut e.get_mut().2;
                                if r.image_desc().is_some() && c.layout != info.layout {
                                    return Err(GraphError::BadAccess {
                                        pass: pd.name.clone(),
                                        resource: r.name.clone(),
                                        access: a.access,
                                        problem: "another access of this pass needs the same subresource in a different layout; split the pass or use one access",
                                    });
                                }
                                *c = merge_info(*c, info);
                            }
                        }
                    }
                }
            }
            let mut pending = PendingBarriers::default();
            let mut waits: BTreeSet<usize> = BTreeSet::new();
            for ((resource, idx), (m, l, info)) in combined {
                let st = &self.states[resource as usize][idx];
                if info.reads && !info.writes && !st.defined {
                    return Err(GraphError::ReadBeforeWrite {
                        pass: pd.name.clone(),
                        resource: self.graph.resources[resource as usize].name.clone(),
                    });
                }
                let out = self.touch(resource, idx, info, lane, sub);
                waits.extend(out.waits);
                if let Some(sig) = out.barrier {
                    pending.push(resource, m, l, sig);
                }
                if let Some((at, sig)) = out.release {
                    releases.push((at, resource, m, l, sig));
                }
            }
            for w in waits {
                add_wait(&mut subs[sub], w);
            }
            subs[sub].passes.push(passes.len());
            passes.push(PlannedPass {
                decl,
                name: pd.name.clone(),
                lane,
                barriers: pending.finish(&self.graph.resources),
            });
        }

        // Exports: final transitions after everything, on lane 0 (the exit).
        let exit = if multi {
            let mut s = Submission {
                lane: 0,
                ..Default::default()
            };
            for lane in 0..self.lanes.len() {
                if let Some(last) = subs.iter().rposition(|s| s.lane == lane) {
                    add_wait(&mut s, last);
                }
            }
            subs.push(s);
            subs.len() - 1
        } else {
            0
        };
        let mut exit_pending = PendingBarriers::default();
        let mut lane1_pending = PendingBarriers::default();
        for (ri, r) in self.graph.resources.iter().enumerate() {
            let Some(export) = r.export else { continue };
            let layers = r.image_desc().map(|d| d.array_layers).unwrap_or(1);
            for idx in 0..r.subresource_count() {
                let (m, l) = (idx as u32 / layers, idx as u32 % layers);
                let (exit_sig, lane1_sig) =
                    self.export(ri, idx, export.access, export.queue_family, multi);
                if let Some(s) = exit_sig {
                    exit_pending.push(ri as u32, m, l, s);
                }
                if let Some(s) = lane1_sig {
                    lane1_pending.push(ri as u32, m, l, s);
                }
            }
        }
        let lane1_barriers = lane1_pending.finish(&self.graph.resources);
        if !lane1_barriers.is_empty() {
            // Releases from the compute family, and final transitions of
            // what it owns, happen on a lane-1 submission the exit waits for.
            let mut s = Submission {
                lane: 1,
                end_barriers: lane1_barriers,
                ..Default::default()
            };
            for lane in 0..self.lanes.len() {
                if let Some(last) = subs[..exit].iter().rposition(|s| s.lane == lane) {
                    add_wait(&mut s, last);
                }
            }
            subs.insert(exit, s);
            let new_exit = exit + 1;
            add_wait(&mut subs[new_exit], exit);
        }
        let exit = subs.len() - 1;
        subs[exit]
            .end_barriers
            .extend(exit_pending.finish(&self.graph.resources));

        // Releases go to the end of the submission that last touched the
        // resource on its owning lane (or that lane's prologue).
        let mut by_sub: BTreeMap<usize, PendingBarriers> = BTreeMap::new();
        for (at, r, m, l, sig) in releases {
            let s = match at {
                ReleaseAt::Submission(s) => s,
                ReleaseAt::Prologue(lane) => lane.min(subs.len() - 1),
            };
            by_sub.entry(s).or_default().push(r, m, l, sig);
        }
        for (s, p) in by_sub {
            let mut b = p.finish(&self.graph.resources);
            b.append(&mut subs[s].end_barriers);
            subs[s].end_barriers = b;
        }

        let mut subs = drop_empty(subs, multi);
        if multi {
            // Every lane starts after the entry, so the caller's waits (on
            // the entry) cover all lanes. After dropping empty submissions:
            // an empty prologue's wait would otherwise be lost.
            for lane in 0..self.lanes.len() {
                if let Some(first) = subs.iter().skip(1).position(|s| s.lane == lane) {
                    add_wait(&mut subs[first + 1], 0);
                }
            }
        }

        let graphics_family = self.lanes[0].family;
        for sub in subs.iter_mut() {
            if self.lanes[sub.lane].family == graphics_family {
                continue;
            }
            for &pi in &sub.passes {
                passes[pi].barriers.iter_mut().for_each(fit_compute_queue);
            }
            sub.end_barriers.iter_mut().for_each(fit_compute_queue);
        }
        let transients = self.transients(&concurrent_users);
        Ok(Plan {
            lanes: self.lanes.clone(),
            passes,
            submissions: subs,
            transients,
            resource_names: self
                .graph
                .resources
                .iter()
                .map(|r| r.name.clone())
                .collect(),
            graph_id: self.graph.id,
        })
    }

    fn transients(&self, users: &BTreeMap<u32, BTreeSet<u32>>) -> Vec<Transient> {
        let mut out = Vec::new();
        for (ri, r) in self.graph.resources.iter().enumerate() {
            if r.is_imported() {
                continue;
            }
            let mut image_usage = vk::ImageUsageFlags::empty();
            let mut buffer_usage = vk::BufferUsageFlags::empty();
            let mut used = false;
            for p in &self.graph.passes {
                for a in p.accesses.iter().filter(|a| a.resource as usize == ri) {
                    image_usage |= a.access.info().image_usage;
                    buffer_usage |= a.access.info().buffer_usage;
                    used = true;
                }
            }
            if !used {
                continue;
            }
            let families = users.get(&(ri as u32)).cloned().unwrap_or_default();
            let concurrent_families = if r.concurrent && families.len() > 1 {
                families.into_iter().collect()
            } else {
                Vec::new()
            };
            out.push(match r.kind {
                ResourceKind::Image(desc) => Transient::Image {
                    resource: ri as u32,
                    name: r.name.clone(),
                    desc,
                    usage: image_usage,
                    concurrent_families,
                },
                ResourceKind::Buffer(b) => Transient::Buffer {
                    resource: ri as u32,
                    name: r.name.clone(),
                    size: b.size,
                    usage: buffer_usage,
                    concurrent_families,
                },
            });
        }
        out
    }

    /// Simulates one access of one subresource and says what it needs.
    fn touch(
        &mut self,
        resource: u32,
        idx: usize,
        info: AccessInfo,
        lane: usize,
        sub: usize,
    ) -> Outcome {
        let r = &self.graph.resources[resource as usize];
        let is_image = matches!(r.kind, ResourceKind::Image(_));
        let family = self.lanes[lane].family;
        let concurrent = r.is_concurrent();
        let st = &mut self.states[resource as usize][idx];
        let need_layout = if is_image {
            info.layout
        } else {
            vk::ImageLayout::UNDEFINED
        };
        let layout_change = is_image && st.layout != need_layout;
        let transfer = st.defined && !concurrent && st.owner.is_some_and(|o| o != family);
        let heavy = info.writes || layout_change || transfer;
        // A barrier on this lane already made the last write available (it
        // is visible to some access here): ordering after it needs only an
        // execution dependency, and making it visible needs no src access.
        let available = st.write.is_some_and(|w| w.lane == lane) && !st.visible_access.is_empty();

        let mut deps: Vec<(Touch, bool)> = Vec::new();
        if let Some(w) = st.write {
            let seen = w.lane == lane
                && st.visible_stage.contains(info.stage)
                && st.visible_access.contains(info.access);
            if heavy || !seen {
                deps.push((w, true));
            }
        }
        if heavy {
            deps.extend(st.reads.iter().map(|&t| (t, false)));
        }

        let mut out = Outcome {
            barrier: None,
            release: None,
            waits: Vec::new(),
        };
        let mut src_stage = vk::PipelineStageFlags2::NONE;
        let mut src_access = vk::AccessFlags2::NONE;
        let mut chained = false;
        let mut owner_stage = vk::PipelineStageFlags2::NONE;
        let mut owner_access = vk::AccessFlags2::NONE;
        let mut owner_last: Option<ReleaseAt> = None;
        for (t, is_write) in &deps {
            if transfer {
                // Everything before the transfer happened on the owner's lane.
                owner_stage |= t.stage;
                if *is_write {
                    owner_access |= t.access;
                }
                let at = match t.submission {
                    Some(s) => ReleaseAt::Submission(s),
                    None => ReleaseAt::Prologue(t.lane),
                };
                owner_last = Some(owner_last.map_or(at, |o| o.max(at)));
                continue;
            }
            match t.submission {
                Some(s) if t.lane != lane => {
                    out.waits.push(s);
                    chained = true;
                }
                Some(_) => {
                    src_stage |= t.stage;
                    if *is_write && !available {
                        src_access |= t.access;
                    }
                }
                None => {
                    // The caller's own work before the frame: on the same
                    // queue a barrier orders it; on another queue the entry
                    // semaphore does and the barrier chains to it.
                    src_stage |= t.stage;
                    if *is_write && !available {
                        src_access |= t.access;
                    }
                    if !self.lanes[t.lane].same_queue_as_graphics
                        || !self.lanes[lane].same_queue_as_graphics
                    {
                        chained = true;
                    }
                }
            }
        }
        let (src_family, dst_family) = match (transfer, st.owner) {
            (true, Some(o)) => (o, family),
            _ => (IGNORED, IGNORED),
        };
        if transfer {
            let at = owner_last.unwrap_or(ReleaseAt::Prologue(0));
            let release = Sig {
                src_stage: owner_stage,
                src_access: owner_access,
                dst_stage: vk::PipelineStageFlags2::NONE,
                dst_access: vk::AccessFlags2::NONE,
                old_layout: st.layout,
                new_layout: need_layout,
                src_family,
                dst_family,
            };
            out.waits.push(match at {
                ReleaseAt::Submission(s) => s,
                ReleaseAt::Prologue(l) => l,
            });
            out.release = Some((at, release));
            chained = true;
        }
        if !st.defined && layout_change {
            // A fresh transient may share memory with the previous frame's
            // copy; chaining to the frame's entry wait orders it after that.
            src_stage |= info.stage;
        }
        if chained && (layout_change || transfer || src_stage != vk::PipelineStageFlags2::NONE) {
            src_stage |= info.stage;
        }
        let needs_barrier = layout_change || transfer || src_stage != vk::PipelineStageFlags2::NONE;
        if needs_barrier {
            out.barrier = Some(Sig {
                src_stage,
                src_access: if transfer {
                    vk::AccessFlags2::NONE
                } else {
                    src_access
                },
                dst_stage: info.stage,
                dst_access: info.access,
                old_layout: if is_image {
                    st.layout
                } else {
                    vk::ImageLayout::UNDEFINED
                },
                new_layout: need_layout,
                src_family,
                dst_family,
            });
        }

        let me = Touch {
            lane,
            submission: Some(sub),
            stage: info.stage,
            access: info.access,
        };
        if info.writes {
            st.write = Some(me);
            st.reads.clear();
            st.visible_stage = vk::PipelineStageFlags2::NONE;
            st.visible_access = vk::AccessFlags2::NONE;
            st.defined = true;
        } else if layout_change || transfer {
            // The transition is itself a write that later accesses order after.
            st.write = Some(Touch {
                access: vk::AccessFlags2::NONE,
                ..me
            });
            st.reads.clear();
            st.visible_stage = info.stage;
            st.visible_access = info.access;
        } else {
            if let Some(w) = st.write {
                if w.lane == lane && needs_barrier {
                    st.visible_stage |= info.stage;
                    st.visible_access |= info.access;
                }
            }
            match st
                .reads
                .iter_mut()
                .find(|t| t.lane == lane && t.submission == Some(sub))
            {
                Some(t) => t.stage |= info.stage,
                None => st.reads.push(Touch {
                    access: vk::AccessFlags2::NONE,
                    ..me
                }),
            }
        }
        st.layout = need_layout;
        st.owner = if concurrent || !st.defined {
            None
        } else {
            Some(family)
        };
        out
    }

    /// The final transition of one exported subresource: (barrier on the
    /// exit submission, barrier on lane 1's export submission). A barrier
    /// must run on a queue of the family that owns the subresource, so work
    /// for an image the compute family owns goes on lane 1.
    fn export(
        &mut self,
        resource: usize,
        idx: usize,
        access: Access,
        family: Option<u32>,
        multi: bool,
    ) -> (Option<Sig>, Option<Sig>) {
        let r = &self.graph.resources[resource];
        let is_image = matches!(r.kind, ResourceKind::Image(_));
        let concurrent = r.is_concurrent();
        let st = &mut self.states[resource][idx];
        let info = access.info();
        let need_layout = if is_image {
            info.layout
        } else {
            vk::ImageLayout::UNDEFINED
        };
        let owner = st.owner;
        // QUEUE_FAMILY_IGNORED names no family: nothing to hand over.
        let family = family.filter(|&f| f != IGNORED);
        let target = family.or(owner).unwrap_or(self.lanes[0].family);
        let transfer = st.defined && !concurrent && owner.is_some_and(|o| o != target);
        let mut src_stage = st.write.map(|w| w.stage).unwrap_or_default();
        let src_access = st.write.map(|w| w.access).unwrap_or_default();
        for t in &st.reads {
            src_stage |= t.stage;
        }
        if src_stage == vk::PipelineStageFlags2::NONE
            && !(is_image && st.layout != need_layout)
            && !transfer
        {
            return (None, None);
        }
        if multi {
            // The exit waits on every lane; chain everything to that wait.
            src_stage = vk::PipelineStageFlags2::ALL_COMMANDS;
        }
        let lane1_family = self.lanes.get(1).map(|l| l.family);
        let old_layout = if is_image {
            st.layout
        } else {
            vk::ImageLayout::UNDEFINED
        };
        let base = Sig {
            src_stage,
            src_access,
            dst_stage: info.stage,
            dst_access: info.access,
            old_layout,
            new_layout: need_layout,
            src_family: IGNORED,
            dst_family: IGNORED,
        };
        st.layout = need_layout;
        let owned_by_lane1 = multi
            && !concurrent
            && owner.is_some()
            && owner == lane1_family
            && owner != Some(self.lanes[0].family);
        if !transfer {
            return if owned_by_lane1 {
                (None, Some(base))
            } else {
                (Some(base), None)
            };
        }
        let (o, t) = (owner.unwrap_or(target), target);
        let release = Sig {
            dst_stage: vk::PipelineStageFlags2::NONE,
            dst_access: vk::AccessFlags2::NONE,
            src_family: o,
            dst_family: t,
            ..base
        };
        // The acquire runs on the exit, which waited on every lane.
        let acquire = Sig {
            src_stage: vk::PipelineStageFlags2::ALL_COMMANDS,
            src_access: vk::AccessFlags2::NONE,
            src_family: o,
            dst_family: t,
            ..base
        };
        st.owner = Some(t);
        let from_lane1 = lane1_family == Some(o) && o != self.lanes[0].family;
        match (from_lane1, t == self.lanes[0].family) {
            // compute family -> graphics: release on lane 1, acquire on the exit
            (true, true) => (Some(acquire), Some(release)),
            // compute family -> elsewhere: release only; the caller acquires
            (true, false) => (None, Some(release)),
            // graphics family -> elsewhere: release on the exit
            (false, _) => (Some(release), None),
        }
    }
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
