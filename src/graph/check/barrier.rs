//! Checking one barrier of a submission: its target, its layouts, its
//! ownership side and what it orders and makes visible.

use super::*;

/// What a barrier of one submission is checked against.
pub(super) struct BarrierCtx<'p> {
    pub(super) si: usize,
    pub(super) lane: usize,
    pub(super) family: u32,
    pub(super) multi: bool,
    /// Stages the submission's queue family supports.
    pub(super) supported: S,
    /// The submission's `reach`, extended by each barrier it chains with.
    pub(super) reach: BTreeMap<usize, Cover>,
    pub(super) sharing: &'p [Sharing],
}

impl BarrierCtx<'_> {
    /// Checks `b` and applies it to `state` and to the waits it chains with.
    pub(super) fn barrier(
        &mut self,
        graph: &FrameGraph<'_>,
        state: &mut [Vec<Sub>],
        b: &Barrier,
        problems: &mut Vec<Finding>,
    ) {
        if !self.supported.contains(b.src_stage | b.dst_stage) {
            problems.push(Finding::new(FindingKind::UnsupportedStage, format!(
                "barrier on resource {} in submission {} names stages {:?} -> {:?}, which family {} (compute only) does not support",
                b.resource, self.si, b.src_stage, b.dst_stage, self.family
            )));
        }
        apply_barrier(graph, state, b, self, problems);
        chain_waits(&mut self.reach, b);
    }

    /// Whether an earlier event completed before the first scope of a
    /// barrier at `src` in this submission: through a wait covering one of
    /// those stages, or (the caller's use before the frame) at all.
    pub(super) fn reached(&self, e: &Event, src: S) -> bool {
        match e.submission {
            Some(s) => self
                .reach
                .get(&s)
                .is_some_and(|c| c.ordered.intersects(first_scope(src))),
            None => {
                self.multi && e.lane != self.lane && (self.si == 0 || self.reach.contains_key(&0))
            }
        }
    }
}

pub(super) fn apply_barrier(
    graph: &FrameGraph<'_>,
    state: &mut [Vec<Sub>],
    b: &Barrier,
    cx: &BarrierCtx<'_>,
    problems: &mut Vec<Finding>,
) {
    let (Some(subs), Some(res)) = (
        state.get_mut(b.resource as usize),
        graph.resources.get(b.resource as usize),
    ) else {
        problems.push(Finding::new(
            FindingKind::Barrier,
            format!("barrier names missing resource {}", b.resource),
        ));
        return;
    };
    let name = &res.name;
    let (indices, old, new): (Vec<usize>, _, _) = match (b.target, res.image_desc()) {
        (
            BarrierTarget::Image {
                range,
                old_layout,
                new_layout,
            },
            Some(d),
        ) => {
            let Subresources {
                base_mip,
                mip_count,
                base_layer,
                layer_count,
            } = range;
            if base_mip + mip_count > d.mip_levels
                || base_layer + layer_count > d.array_layers
                || mip_count == 0
                || layer_count == 0
            {
                problems.push(Finding::new(
                    FindingKind::Barrier,
                    format!("barrier on '{name}' names subresources outside the image"),
                ));
                return;
            }
            let layers = d.array_layers;
            let idx = (base_mip..base_mip + mip_count)
                .flat_map(|m| {
                    (base_layer..base_layer + layer_count).map(move |l| (m * layers + l) as usize)
                })
                .collect();
            (idx, old_layout, new_layout)
        }
        (BarrierTarget::Buffer, None) => (
            vec![0],
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::UNDEFINED,
        ),
        _ => {
            problems.push(Finding::new(
                FindingKind::Barrier,
                format!("barrier on '{name}' has the wrong kind of target"),
            ));
            return;
        }
    };
    let exclusive = cx.sharing.get(b.resource as usize) == Some(&Sharing::Exclusive);
    let is_image = res.image_desc().is_some();
    for i in indices {
        let st = &mut subs[i];
        if is_image && old == vk::ImageLayout::UNDEFINED && old != new && st.defined {
            problems.push(Finding::new(
                FindingKind::Contents,
                format!("barrier on '{name}' discards its defined contents (old layout UNDEFINED)"),
            ));
        }
        if b.is_ownership_transfer() {
            if !exclusive {
                problems.push(Finding::new(
                    FindingKind::Ownership,
                    format!("ownership transfer of '{name}', which is shared CONCURRENTLY"),
                ));
            }
            if b.src_family == cx.family && b.dst_family != cx.family {
                if old != vk::ImageLayout::UNDEFINED && old != st.layout {
                    problems.push(Finding::new(
                        FindingKind::Layout,
                        format!(
                            "release of '{name}' from {old:?} but it is in {:?}",
                            st.layout
                        ),
                    ));
                }
                if exclusive && st.owner.is_some_and(|o| o != cx.family) {
                    problems.push(Finding::new(
                        FindingKind::Ownership,
                        format!(
                            "release of '{name}' on family {}, but family {:?} owns it",
                            cx.family, st.owner
                        ),
                    ));
                }
                st.owner = None;
                let covered = st.write.iter().chain(st.reads.iter()).all(|e| {
                    cx.reached(e, b.src_stage)
                        || (e.lane == cx.lane
                            && first_scope(b.src_stage).intersects(e.stage | e.chain))
                });
                if !covered {
                    problems.push(Finding::new(
                        FindingKind::Hazard,
                        format!("release of '{name}' is not ordered after earlier accesses"),
                    ));
                }
                st.released = Some((b.src_family, b.dst_family, old, new, cx.si));
            } else if b.dst_family == cx.family {
                match st.released.take() {
                    Some((sf, df, o, n, rs)) if sf == b.src_family && df == b.dst_family && o == old && n == new && cx.reach.contains_key(&rs) => {
                        st.layout = new;
                        if exclusive && st.defined {
                            st.owner = Some(cx.family);
                        }
                        // The acquire is a new write in the eyes of later accesses.
                        st.write = Some(Event { submission: Some(cx.si), lane: cx.lane, stage: b.dst_stage, access: A::NONE, chain: second_scope(b.dst_stage), visible: b.dst_access });
                        st.reads.clear();
                    }
                    other => problems.push(Finding::new(FindingKind::Ownership, format!("acquire of '{name}' in submission {} has no matching, waited-for release ({other:?})", cx.si))),
                }
            } else {
                problems.push(Finding::new(
                    FindingKind::Ownership,
                    format!(
                        "transfer of '{name}' recorded on family {}, which is neither side",
                        cx.family
                    ),
                ));
            }
            continue;
        }
        if exclusive && old != vk::ImageLayout::UNDEFINED {
            if let Some(o) = st.owner.filter(|&o| o != cx.family) {
                problems.push(Finding::new(
                    FindingKind::Ownership,
                    format!(
                        "barrier on '{name}' recorded on family {}, but family {o} owns it",
                        cx.family
                    ),
                ));
            }
        }
        if old != vk::ImageLayout::UNDEFINED && old != st.layout {
            problems.push(Finding::new(
                FindingKind::Layout,
                format!(
                    "barrier on '{name}' transitions from {old:?} but it is in {:?}",
                    st.layout
                ),
            ));
        }
        if old != new {
            let covered = st.write.iter().chain(st.reads.iter()).all(|e| {
                cx.reached(e, b.src_stage)
                    || (e.lane == cx.lane && first_scope(b.src_stage).intersects(e.stage | e.chain))
            });
            if !covered {
                problems.push(Finding::new(
                    FindingKind::Hazard,
                    format!("layout transition of '{name}' is not ordered after earlier accesses"),
                ));
            }
        }
        if let Some(w) = st.write.as_mut() {
            w.apply(b, cx.lane);
        }
        for r in st.reads.iter_mut() {
            r.apply(b, cx.lane);
        }
        if old != new {
            st.layout = new;
            // Contents survive a transition only if the last write was made
            // available to it; UNDEFINED discards them on purpose.
            let visible = match &st.write {
                _ if old == vk::ImageLayout::UNDEFINED => b.dst_access,
                Some(w) if cx.reached(w, b.src_stage) => b.dst_access,
                Some(w) => w.visible & b.dst_access,
                None => b.dst_access,
            };
            st.write = Some(Event {
                submission: Some(cx.si),
                lane: cx.lane,
                stage: b.dst_stage,
                access: A::NONE,
                chain: second_scope(b.dst_stage),
                visible,
            });
            st.reads.clear();
        }
    }
}
