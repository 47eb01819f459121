//! The independent plan checker, and random graphs replayed through it.

use super::*;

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
    let i = sampled_import(&mut g, 0);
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
    let (g, i) = written_on_async_and_exported(Access::ComputeSampledRead, None);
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
pub(super) const IMPORT_STATES: [Access; 7] = {
    let a = super::text::ANY_ACCESS;
    [a[0], a[1], a[2], a[3], a[4], a[5], Access::General]
};
pub(super) const EXPORT_STATES: [Access; 4] = [
    Access::ComputeSampledRead,
    Access::FragmentSampledRead,
    Access::ComputeStorageRead,
    Access::General,
];
/// Accesses of random passes; async-compute passes use the first four.
/// (The compute, fragment, attachment and transfer ones of `ANY_ACCESS`.)
pub(super) const PASS_ACCESSES: [Access; 8] = {
    let a = super::text::ANY_ACCESS;
    [a[1], a[2], a[3], a[4], a[5], a[6], a[8], a[9]]
};

#[derive(Debug, Clone)]
pub(super) struct ImportSpec {
    pub(super) current: usize,
    /// 0: graphics family, 1: compute family, 2: QUEUE_FAMILY_IGNORED.
    pub(super) family: u8,
    /// (state, 0: keep family, 1: graphics, 2: compute, 3: a foreign
    /// family, 4: QUEUE_FAMILY_IGNORED).
    pub(super) export: Option<(usize, u8)>,
}

#[derive(Debug, Clone)]
pub(super) struct ResSpec {
    pub(super) buffer: bool,
    pub(super) mips: u32,
    pub(super) layers: u32,
    pub(super) import: Option<ImportSpec>,
    pub(super) concurrent: bool,
}

#[derive(Debug, Clone)]
pub(super) struct AccessSpec {
    pub(super) resource: usize,
    pub(super) access: usize,
    pub(super) whole: bool,
    pub(super) mips: (u32, u32),
    pub(super) layers: (u32, u32),
}

#[derive(Debug, Clone)]
pub(super) struct PassSpec {
    pub(super) async_lane: bool,
    pub(super) accesses: Vec<AccessSpec>,
    pub(super) after: Vec<usize>,
}

#[derive(Debug, Clone)]
pub(super) struct Recipe {
    pub(super) resources: Vec<ResSpec>,
    pub(super) passes: Vec<PassSpec>,
}

pub(super) fn recipe() -> impl Strategy<Value = Recipe> {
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
pub(super) struct Built {
    pub(super) graph: FrameGraph<'static>,
    /// Per resource: whether its contents may be discarded at frame start.
    pub(super) discardable: Vec<bool>,
}

#[derive(Clone, Copy)]
pub(super) enum Handle {
    Image(ImageHandle),
    Buffer(BufferHandle),
}

/// A subresource rectangle a pass already uses: (resource, mip range,
/// layer range, layout).
type Used = (usize, (u32, u32), (u32, u32), L);

/// The buffer counterpart of an image access (sampling becomes uniform reads).
pub(super) fn for_buffer(a: Access) -> Access {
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
pub(super) fn build(r: &Recipe, two_families: bool) -> Built {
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
pub(super) const SETUPS: [(QueueSetup, LaneMode, bool); 3] = [
    (ONE_FAMILY, LaneMode::Single, false),
    (ONE_FAMILY, LaneMode::Split, false),
    (TWO_FAMILIES, LaneMode::Auto, true),
];

/// A copy of `plan` without the barrier at `n` in `barriers_in_order`.
pub(super) fn without_barrier(plan: &Plan, n: usize) -> Plan {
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
