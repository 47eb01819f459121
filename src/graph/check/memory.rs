//! Checking the plan's memory placement: every transient image has one
//! region, the lifetimes the plan states are the ones its passes give, no
//! two occupants of a region are alive at once, and every occupant takes
//! the region over only after each use of the ones before it (its own
//! barrier's first scope covers them, or a wait does). Taking it over destroys the
//! others' contents, so a later read of them is reported as a read of
//! contents nothing wrote.

use super::*;

/// The regions' occupants and every use of them so far.
pub(super) struct SharedMemory {
    region_of: Vec<Option<usize>>,
    /// Per region: (resource, use) in the order they happened.
    uses: Vec<Vec<(usize, Event)>>,
}

/// The first and last plan pass that touch each resource.
fn lifetimes(graph: &FrameGraph<'_>, plan: &Plan) -> Vec<Option<(usize, usize)>> {
    let mut out: Vec<Option<(usize, usize)>> = vec![None; graph.resources.len()];
    for (pi, p) in plan.passes.iter().enumerate() {
        let Some(decl) = graph.passes.get(p.decl) else {
            continue;
        };
        for a in &decl.accesses {
            if let Some(l) = out.get_mut(a.resource as usize) {
                *l = Some(l.map_or((pi, pi), |(f, _)| (f, pi)));
            }
        }
    }
    out
}

impl SharedMemory {
    pub(super) fn new(graph: &FrameGraph<'_>, plan: &Plan, problems: &mut Vec<Finding>) -> Self {
        let name = |r: usize| {
            graph
                .resources
                .get(r)
                .map_or_else(|| format!("#{r}"), |d| d.name.clone())
        };
        let lives = lifetimes(graph, plan);
        let mut region_of: Vec<Option<usize>> = vec![None; graph.resources.len()];
        for (ri, region) in plan.memory.iter().enumerate() {
            for (k, o) in region.occupants.iter().enumerate() {
                let r = o.resource as usize;
                let is_image = plan
                    .transients
                    .iter()
                    .any(|t| t.resource() == o.resource && matches!(t, Transient::Image { .. }));
                if !is_image {
                    problems.push(Finding::new(
                        FindingKind::Structure,
                        format!(
                            "memory region {ri} holds '{}', which is no transient image",
                            name(r)
                        ),
                    ));
                    continue;
                }
                match region_of[r] {
                    Some(other) => problems.push(Finding::new(
                        FindingKind::Structure,
                        format!("'{}' lies in memory regions {other} and {ri}", name(r)),
                    )),
                    None => region_of[r] = Some(ri),
                }
                if lives[r] != Some((o.first_pass, o.last_pass)) {
                    problems.push(Finding::new(
                        FindingKind::Structure,
                        format!(
                            "memory region {ri} says '{}' is alive in passes {}-{}, but its passes are {:?}",
                            name(r),
                            o.first_pass,
                            o.last_pass,
                            lives[r]
                        ),
                    ));
                }
                if let Some(prev) = k.checked_sub(1).map(|p| region.occupants[p]) {
                    if prev.last_pass >= o.first_pass {
                        problems.push(Finding::new(
                            FindingKind::Aliasing,
                            format!(
                                "'{}' (passes {}-{}) and '{}' (passes {}-{}) share memory region {ri} while both are alive",
                                name(prev.resource as usize),
                                prev.first_pass,
                                prev.last_pass,
                                name(r),
                                o.first_pass,
                                o.last_pass
                            ),
                        ));
                    }
                }
            }
        }
        for t in &plan.transients {
            if matches!(t, Transient::Image { .. }) && region_of[t.resource() as usize].is_none() {
                problems.push(Finding::new(
                    FindingKind::Structure,
                    format!(
                        "transient image '{}' has no memory region",
                        name(t.resource() as usize)
                    ),
                ));
            }
        }
        Self {
            region_of,
            uses: vec![Vec::new(); plan.memory.len()],
        }
    }

    /// Before `b` is applied: a transition from UNDEFINED is where its
    /// image takes the region over, so every use of the other occupants
    /// must be in the barrier's first scope (or done before a wait), and
    /// their contents are gone from here on.
    pub(super) fn before_barrier(
        &mut self,
        graph: &FrameGraph<'_>,
        state: &mut [Vec<Sub>],
        b: &Barrier,
        cx: &BarrierCtx<'_>,
        problems: &mut Vec<Finding>,
    ) {
        let r = b.resource as usize;
        let Some(Some(region)) = self.region_of.get(r).copied() else {
            return;
        };
        let BarrierTarget::Image {
            old_layout,
            new_layout,
            ..
        } = b.target
        else {
            return;
        };
        if old_layout != vk::ImageLayout::UNDEFINED || new_layout == old_layout {
            return;
        }
        for (other, e) in &self.uses[region] {
            if *other == r {
                continue;
            }
            let covered = cx.reached(e, b.src_stage)
                || (e.lane == cx.lane && first_scope(b.src_stage).intersects(e.stage | e.chain));
            if !covered {
                problems.push(Finding::new(
                    FindingKind::Aliasing,
                    format!(
                        "'{}' takes over memory region {region} in submission {} before a use of '{}' at {:?} is done",
                        graph.resources[r].name, cx.si, graph.resources[*other].name, e.stage
                    ),
                ));
            }
        }
        for (other, owner) in self.region_of.iter().enumerate() {
            if other == r || *owner != Some(region) {
                continue;
            }
            for st in state[other].iter_mut() {
                st.layout = vk::ImageLayout::UNDEFINED;
                st.defined = false;
                st.write = None;
                st.reads.clear();
                st.owner = None;
            }
        }
        self.uses[region].push((
            r,
            Event {
                submission: Some(cx.si),
                lane: cx.lane,
                stage: b.dst_stage,
                access: A::NONE,
                chain: second_scope(b.dst_stage),
                visible: A::NONE,
            },
        ));
    }

    /// After `b` is applied: a barrier's execution dependency covers every
    /// earlier command of its queue, whatever resource it names.
    pub(super) fn after_barrier(&mut self, b: &Barrier, lane: usize) {
        for uses in &mut self.uses {
            for (_, e) in uses.iter_mut() {
                e.apply(b, lane);
            }
        }
    }

    /// Records a use for the takeovers after it. (A later use of the new
    /// occupant needs no check of its own: the checker already orders it
    /// after that occupant's transition from UNDEFINED, which the takeover
    /// check orders after every use before it.)
    pub(super) fn record_use(&mut self, resource: usize, e: Event) {
        if let Some(Some(region)) = self.region_of.get(resource).copied() {
            self.uses[region].push((resource, e));
        }
    }
}
