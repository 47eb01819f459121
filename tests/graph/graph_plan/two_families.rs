//! Plans on a synthetic device with a distinct async-compute family:
//! ownership transfers, concurrent sharing, exports.

use super::*;

/// depth (family 0) -> async "ao" reads it, writes transient A -> graphics
/// "compose" reads A, writes an imported output exported to family 0.
pub(super) fn two_family_graph() -> (FrameGraph<'static>, [ImageHandle; 3]) {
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
pub(super) struct Transfer {
    pub(super) submission: usize,
    pub(super) family: u32,
    pub(super) barrier: Barrier,
}

pub(super) fn transfers(plan: &Plan) -> (Vec<Transfer>, Vec<Transfer>) {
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
    let i = sampled_import(&mut g, 0);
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
        let (g, i) = written_on_async_and_exported(Access::ComputeSampledRead, family);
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
    let (g, _) = written_on_async_and_exported(Access::FragmentSampledRead, Some(0));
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
    let i = sampled_import(&mut g, 0);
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
