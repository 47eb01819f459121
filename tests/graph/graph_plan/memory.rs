//! Transients placed by lifetime: which images share a memory region, the
//! barrier that hands a region over, and the checker's proof that no two
//! images alive at once share bytes.

use super::*;

/// p0 writes a; p1 reads a, writes b; p2 reads b, writes c (a colour
/// attachment on the graphics lane, a storage image on the async one); p3
/// reads c into an import. a (passes 0-1) and c (passes 2-3) never live
/// together.
fn chain(queue_of_c: QueueClass) -> (FrameGraph<'static>, [ImageHandle; 3]) {
    let write_c = match queue_of_c {
        QueueClass::Graphics => Access::ColorAttachmentWrite,
        QueueClass::AsyncCompute => Access::ComputeStorageWrite,
    };
    chain_writing_c(queue_of_c, write_c)
}

/// [`chain`] with p2 writing c by `write_c`.
fn chain_writing_c(
    queue_of_c: QueueClass,
    write_c: Access,
) -> (FrameGraph<'static>, [ImageHandle; 3]) {
    let mut g = FrameGraph::new();
    let a = g.create_image("a", desc(1));
    let b = g.create_image("b", ImageDesc::new_2d(64, 64, vk::Format::R8_UNORM));
    let c = g.create_image("c", desc(1));
    let out = g.import_image(
        "out",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let a = write_pass(&mut g, "p0", GFX, a, Access::ComputeStorageWrite);
    let b = {
        let mut p = g.add_pass("p1", GFX);
        p.read(a, Access::ComputeSampledRead);
        p.write(b, Access::ComputeStorageWrite)
    };
    let c = {
        let mut p = g.add_pass("p2", queue_of_c);
        p.read(b, Access::ComputeSampledRead);
        p.write(c, write_c)
    };
    let mut p = g.add_pass("p3", queue_of_c);
    p.read(c, Access::ComputeSampledRead);
    let _ = p.write(out, Access::ComputeStorageWrite);
    (g, [a, b, c])
}

fn occupants(plan: &Plan) -> Vec<Vec<(String, usize, usize)>> {
    plan.memory
        .iter()
        .map(|r| {
            r.occupants
                .iter()
                .map(|o| {
                    (
                        plan.resource_names[o.resource as usize].clone(),
                        o.first_pass,
                        o.last_pass,
                    )
                })
                .collect()
        })
        .collect()
}

fn kinds(g: &FrameGraph<'_>, plan: &Plan) -> Vec<FindingKind> {
    check_plan(g, plan).iter().map(|f| f.kind).collect()
}

#[test]
fn transients_whose_lifetimes_do_not_overlap_take_turns_in_one_region() {
    let (g, [_, _, c]) = chain(GFX);
    for (queues, mode) in [
        (ONE_FAMILY, LaneMode::Single),
        (ONE_FAMILY, LaneMode::Split),
    ] {
        let plan = compile(&g, queues, mode);
        assert_eq!(
            occupants(&plan),
            [
                vec![("a".into(), 0, 1), ("c".into(), 2, 3)],
                vec![("b".into(), 1, 2)]
            ],
            "{mode:?}\n{plan}"
        );
        // Counted once, at the larger occupant's size.
        assert_eq!(plan.memory[0].texel_bytes, 64 * 64 * 2);
        assert_eq!(plan.placed_texel_bytes(), 64 * 64 * 3);
        assert_eq!(plan.region_of(c.index()), Some(0));
        assert!(
            plan.to_string()
                .contains("memory region 0, 8192 texel bytes: 'a' passes 0-1, then 'c' passes 2-3"),
            "{plan}"
        );
        // c's first barrier (for a colour attachment) waits for a's uses
        // in compute shaders.
        let on_c = barriers_on(&plan, c);
        assert!(
            on_c[0]
                .src_stage
                .contains(S::COMPUTE_SHADER | S::COLOR_ATTACHMENT_OUTPUT),
            "{:?}",
            on_c[0]
        );
        // Only the takeover waits for a; c's later barriers wait for c.
        assert!(on_c.len() > 1, "{plan}");
        for later in &on_c[1..] {
            assert!(!later.src_stage.contains(S::COMPUTE_SHADER), "{later:?}");
        }
    }
}

#[test]
fn the_checker_refuses_a_takeover_before_the_last_use_is_done() {
    let (g, [_, _, c]) = chain(GFX);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    let p2 = pass_index(&plan, "p2");
    for b in &mut plan.passes[p2].barriers {
        if b.resource == c.index() {
            b.src_stage = S::NONE;
        }
    }
    assert!(
        kinds(&g, &plan).contains(&FindingKind::Aliasing),
        "{:?}",
        check_plan(&g, &plan)
    );
}

#[test]
fn the_checker_refuses_two_live_images_in_one_region() {
    // a and b are alive together in p1: a region holding both is wrong,
    // however the plan states their lifetimes.
    let (g, _) = chain(GFX);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    let mut merged = plan.clone();
    let b = merged.memory.remove(1).occupants[0];
    merged.memory[0].occupants.insert(1, b);
    let found = kinds(&g, &merged);
    assert!(found.contains(&FindingKind::Aliasing), "{found:?}");

    // Stated lifetimes that hide the overlap are caught as well.
    let mut lying = merged.clone();
    lying.memory[0].occupants[1].first_pass = 2;
    lying.memory[0].occupants[1].last_pass = 2;
    let found = kinds(&g, &lying);
    assert!(found.contains(&FindingKind::Structure), "{found:?}");
    assert!(found.contains(&FindingKind::Aliasing), "{found:?}");

    // A transient image left out of every region.
    let mut missing = plan.clone();
    missing.memory.remove(1);
    assert!(kinds(&g, &missing).contains(&FindingKind::Structure));
}

#[test]
fn a_read_after_another_image_took_the_memory_over_is_a_read_of_nothing() {
    // a is read again in p4, after c has written the bytes a lived in.
    let mut g = FrameGraph::new();
    let a = g.create_image("a", desc(1));
    let c = g.create_image("c", desc(1));
    let out = g.import_image(
        "out",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let a = write_pass(&mut g, "p0", GFX, a, Access::ComputeStorageWrite);
    read_pass(&mut g, "p1", GFX, a, Access::ComputeSampledRead);
    let c = write_pass(&mut g, "p2", GFX, c, Access::ComputeStorageWrite);
    read_pass(&mut g, "p3", GFX, c, Access::ComputeSampledRead);
    let mut p = g.add_pass("p4", GFX);
    p.read(a, Access::ComputeSampledRead);
    let _ = p.write(out, Access::ComputeStorageWrite);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    assert_eq!(plan.memory.len(), 2, "a lives until p4: no sharing\n{plan}");

    let mut shared = plan.clone();
    let c_turn = shared.memory.remove(1).occupants[0];
    shared.memory[0].occupants.push(c_turn);
    let found = kinds(&g, &shared);
    assert!(found.contains(&FindingKind::Contents), "{found:?}");
}

#[test]
fn images_that_cross_lanes_or_end_in_an_unread_write_keep_their_memory() {
    // c on the async lane: a (graphics) cannot hand over to it.
    let (g, _) = chain(ASYNC);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Split);
    assert!(plan.memory.iter().all(|r| r.occupants.len() == 1), "{plan}");
    // Single lane: the same graph shares.
    let plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    assert_eq!(plan.memory.len(), 2, "{plan}");

    // w is written and never read: its write may still sit in a cache, so
    // nothing takes its bytes.
    let mut g = FrameGraph::new();
    let w = g.create_image("w", desc(1));
    let c = g.create_image("c", desc(1));
    let out = g.import_image(
        "out",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let _ = write_pass(&mut g, "p0", GFX, w, Access::ComputeStorageWrite);
    let c = write_pass(&mut g, "p1", GFX, c, Access::ComputeStorageWrite);
    let mut p = g.add_pass("p2", GFX);
    p.read(c, Access::ComputeSampledRead);
    let _ = p.write(out, Access::ComputeStorageWrite);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    assert_eq!(plan.memory.len(), 2, "{plan}");

    // Shared CONCURRENTLY between lanes: never placed with another.
    let (g, _) = ping_pong_graph(true);
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    assert!(plan.memory.iter().all(|r| r.occupants.len() == 1), "{plan}");
}

#[test]
fn a_takeover_is_its_own_barrier_not_one_beside_it() {
    // All compute: in p2, b's barrier (COMPUTE -> COMPUTE) orders a's last
    // read before c's writes, but c's own transition from UNDEFINED is
    // part of c's barrier, which one batch does not order after another.
    // Without a wait of its own it may rewrite a's bytes while p1 reads.
    let (g, [a, b, c]) = chain_writing_c(GFX, Access::ComputeStorageWrite);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    assert_eq!(
        plan.region_of(c.index()),
        plan.region_of(a.index()),
        "{plan}"
    );
    let p2 = pass_index(&plan, "p2");
    assert!(
        plan.passes[p2]
            .barriers
            .iter()
            .any(|x| x.resource == b.index()),
        "{plan}"
    );
    for x in &mut plan.passes[p2].barriers {
        if x.resource == c.index() {
            x.src_stage = S::NONE;
        }
    }
    assert!(
        kinds(&g, &plan).contains(&FindingKind::Aliasing),
        "{:?}",
        check_plan(&g, &plan)
    );
}

#[test]
fn a_takeover_waits_for_every_use_not_only_the_first_barrier() {
    // a is written by compute and read by a fragment shader: c's takeover
    // must wait for the fragment read. A wait for compute alone covers a's
    // first barrier (whose scope the fragment barrier extends) but not the
    // read itself.
    let mut g = FrameGraph::new();
    let a = g.create_image("a", desc(1));
    let c = g.create_image("c", desc(1));
    let out = g.import_image(
        "out",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let a = write_pass(&mut g, "p0", GFX, a, Access::ComputeStorageWrite);
    read_pass(&mut g, "p1", GFX, a, Access::FragmentSampledRead);
    let c = write_pass(&mut g, "p2", GFX, c, Access::ComputeStorageWrite);
    let mut p = g.add_pass("p3", GFX);
    p.read(c, Access::ComputeSampledRead);
    let _ = p.write(out, Access::ComputeStorageWrite);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    assert_eq!(
        plan.region_of(c.index()),
        plan.region_of(a.index()),
        "{plan}"
    );
    let p2 = pass_index(&plan, "p2");
    let takeover = plan.passes[p2]
        .barriers
        .iter_mut()
        .find(|x| x.resource == c.index())
        .expect("c's first barrier");
    assert!(takeover.src_stage.contains(S::FRAGMENT_SHADER), "{plan}");
    takeover.src_stage = S::COMPUTE_SHADER;
    assert!(
        kinds(&g, &plan).contains(&FindingKind::Aliasing),
        "{:?}",
        check_plan(&g, &plan)
    );
}

#[test]
fn a_written_subresource_never_read_keeps_a_layered_image_its_memory() {
    // w (two mips of two layers) is written whole and only mip 0 is read:
    // mip 1's write is never made available, so c may not take w's bytes.
    // Read whole, it may.
    for read_all in [false, true] {
        let mut g = FrameGraph::new();
        let w = g.create_image("w", desc(2).with_layers(2));
        let c = g.create_image("c", desc(1));
        let out = g.import_image(
            "out",
            imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
        );
        let w = write_pass(&mut g, "p0", GFX, w, Access::ComputeStorageWrite);
        let range = if read_all {
            Subresources::ALL
        } else {
            Subresources::mip(0)
        };
        g.add_pass("p1", GFX)
            .read_range(w, Access::ComputeSampledRead, range);
        let c = write_pass(&mut g, "p2", GFX, c, Access::ComputeStorageWrite);
        let mut p = g.add_pass("p3", GFX);
        p.read(c, Access::ComputeSampledRead);
        let _ = p.write(out, Access::ComputeStorageWrite);
        let plan = compile(&g, ONE_FAMILY, LaneMode::Single);
        let shared = plan.region_of(c.index()) == plan.region_of(w.index());
        assert_eq!(shared, read_all, "{plan}");
    }
}

#[test]
fn a_takeover_ordered_through_a_chain_of_barriers_is_accepted() {
    // a is last read by a fragment shader in p1; p2's write-after-read
    // barrier on x (fragment -> compute) orders that read before p2's
    // compute work, and c's takeover in p3 waits for compute: ordered
    // through the chain, with no wait for fragment of its own.
    let mut g = FrameGraph::new();
    let a = g.create_image("a", desc(1));
    let c = g.create_image("c", desc(1));
    let x = g.import_image(
        "x",
        imported(desc(1), every_usage(), Access::FragmentSampledRead, 0),
    );
    let out = g.import_image(
        "out",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let a = write_pass(&mut g, "p0", GFX, a, Access::ComputeStorageWrite);
    g.add_pass("p1", GFX)
        .read(a, Access::FragmentSampledRead)
        .read(x, Access::FragmentSampledRead);
    let _ = write_pass(&mut g, "p2", GFX, x, Access::ComputeStorageWrite);
    let c = write_pass(&mut g, "p3", GFX, c, Access::ComputeStorageWrite);
    let mut p = g.add_pass("p4", GFX);
    p.read(c, Access::ComputeSampledRead);
    let _ = p.write(out, Access::ComputeStorageWrite);
    let mut plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    assert_eq!(
        plan.region_of(c.index()),
        plan.region_of(a.index()),
        "{plan}"
    );
    let p2 = pass_index(&plan, "p2");
    assert!(
        plan.passes[p2]
            .barriers
            .iter()
            .any(|b| b.resource == x.index()
                && b.src_stage.contains(S::FRAGMENT_SHADER)
                && b.dst_stage.contains(S::COMPUTE_SHADER)),
        "{plan}"
    );
    let p3 = pass_index(&plan, "p3");
    for b in &mut plan.passes[p3].barriers {
        if b.resource == c.index() {
            b.src_stage = S::COMPUTE_SHADER;
        }
    }
    assert!(
        check_plan(&g, &plan).is_empty(),
        "{:?}",
        check_plan(&g, &plan)
    );
}
