//! Ordering the passes and walking them: lanes and submissions, each
//! access touched in order, the waits between submissions, and the plan.

use super::*;

impl Compiler<'_, '_> {
    /// Dependency-respecting order: declaration order, moved only where an
    /// explicit `after` demands it. Errors on cycles.
    pub(super) fn order(&self) -> Result<Vec<usize>, GraphError> {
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

    pub(super) fn run(mut self) -> Result<Plan, GraphError> {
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

        let transients = self.transients(&concurrent_users);
        let memory = self.place_memory(&mut passes, &transients);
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
        Ok(Plan {
            lanes: self.lanes.clone(),
            passes,
            submissions: subs,
            transients,
            memory,
            resource_names: self
                .graph
                .resources
                .iter()
                .map(|r| r.name.clone())
                .collect(),
            graph_id: self.graph.id,
        })
    }
}
