//! The compiler's walk of each subresource's state: every touch emits the
//! barriers, waits and ownership transfers it needs, exports leave each
//! resource as the caller asked, and transients get their usage and
//! sharing from their users.

use super::*;

impl Compiler<'_, '_> {
    pub(super) fn transients(&self, users: &BTreeMap<u32, BTreeSet<u32>>) -> Vec<Transient> {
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
    pub(super) fn touch(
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
    pub(super) fn export(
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
