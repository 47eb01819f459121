//! Plans on a single graphics family: barriers, lanes joined by semaphores,
//! subresources tracked per mip and layer.

use super::*;

#[test]
fn read_after_read_needs_no_barrier() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", desc(1));
        let t = write_pass(&mut g, "produce", GFX, t, Access::ComputeStorageWrite);
        read_pass(&mut g, "read1", GFX, t, Access::ComputeSampledRead);
        read_pass(&mut g, "read2", GFX, t, Access::ComputeSampledRead);
        let plan = compile(&g, ONE_FAMILY, mode);

        let first = pass_barriers(&plan, "read1");
        assert_eq!(first.len(), 1, "{mode:?}: {first:?}");
        let b = first[0];
        assert_eq!(b.resource, t.index());
        assert_eq!(
            image_target(&b),
            (0, 1, 0, 1, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
        );
        assert_eq!(
            (b.src_stage, b.src_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );
        assert_eq!(
            (b.dst_stage, b.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
        );
        assert_eq!((b.src_family, b.dst_family), (IGNORED, IGNORED));
        assert!(
            pass_barriers(&plan, "read2").is_empty(),
            "{mode:?}: the second read is already visible and in layout:\n{plan}"
        );
    }
}

#[test]
fn reads_of_an_import_already_in_layout_need_no_barrier() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let i = sampled_import(&mut g, 0);
        read_pass(&mut g, "read1", GFX, i, Access::ComputeSampledRead);
        read_pass(&mut g, "read2", GFX, i, Access::ComputeSampledRead);
        let plan = compile(&g, ONE_FAMILY, mode);
        assert_eq!(plan.all_barriers().count(), 0, "{mode:?}:\n{plan}");
    }
}

#[test]
fn split_read_after_read_on_the_other_lane_waits_instead_of_barriers() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let t = write_pass(&mut g, "produce", GFX, t, Access::ComputeStorageWrite);
    read_pass(&mut g, "read1", GFX, t, Access::ComputeSampledRead);
    read_pass(&mut g, "read2", ASYNC, t, Access::ComputeSampledRead);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Split);
    assert!(pass_barriers(&plan, "read2").is_empty(), "{plan}");
    assert_eq!(plan.passes[pass_index(&plan, "read2")].lane, 1);
    assert!(waits_on(
        &plan,
        submission_of(&plan, "read2"),
        submission_of(&plan, "read1")
    ));
}

#[test]
fn write_after_read_of_an_import_is_an_execution_dependency_only() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let i = g.import_image(
            "i",
            imported(desc(1), every_usage(), Access::ComputeStorageRead, 0),
        );
        read_pass(&mut g, "read", GFX, i, Access::ComputeStorageRead);
        let _ = write_pass(&mut g, "write", GFX, i, Access::ComputeStorageWrite);
        let plan = compile(&g, ONE_FAMILY, mode);
        assert!(pass_barriers(&plan, "read").is_empty(), "{mode:?}:\n{plan}");
        let w = pass_barriers(&plan, "write");
        assert_eq!(w.len(), 1, "{mode:?}:\n{plan}");
        let b = w[0];
        assert_eq!(b.src_stage, S::COMPUTE_SHADER);
        assert_eq!(b.src_access, A::NONE, "{mode:?}: WAR needs no availability");
        assert_eq!(
            (b.dst_stage, b.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );
        assert_eq!(layouts(&b), (L::GENERAL, L::GENERAL));
        assert!(!b.is_layout_transition());
        assert!(!b.is_ownership_transfer());
    }
}

#[test]
fn write_after_read_of_a_visible_write_is_an_execution_dependency_only() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", desc(1));
        let t = write_pass(&mut g, "produce", GFX, t, Access::ComputeStorageWrite);
        read_pass(&mut g, "read", GFX, t, Access::ComputeStorageRead);
        let _ = write_pass(&mut g, "overwrite", GFX, t, Access::ComputeStorageWrite);
        let plan = compile(&g, ONE_FAMILY, mode);
        let r = pass_barriers(&plan, "read");
        assert_eq!(r.len(), 1);
        assert_eq!(
            r[0].src_access,
            A::SHADER_STORAGE_WRITE,
            "RAW needs the write"
        );
        let w = pass_barriers(&plan, "overwrite");
        assert_eq!(w.len(), 1, "{mode:?}:\n{plan}");
        let b = w[0];
        assert_eq!(b.src_stage, S::COMPUTE_SHADER);
        assert_eq!(
            b.src_access,
            A::NONE,
            "{mode:?}: the earlier write is already available; WAR needs no memory dependency"
        );
        assert_eq!(
            (b.dst_stage, b.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );
        assert_eq!(layouts(&b), (L::GENERAL, L::GENERAL));
    }
}

#[test]
fn only_fresh_contents_are_discarded() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let t = g.create_image("fresh", desc(1));
        let i = g.import_image(
            "kept",
            imported(desc(1), every_usage(), Access::FragmentSampledRead, 0),
        );
        let n = g.import_image(
            "discardable",
            imported(desc(1), every_usage(), Access::Nothing, 0),
        );
        let (t, i, n) = {
            let mut p = g.add_pass("write", GFX);
            // The next access writes, which is no reason to drop contents.
            (
                p.write(t, Access::ComputeStorageWrite),
                p.write(i, Access::ComputeStorageWrite),
                p.write(n, Access::ComputeStorageWrite),
            )
        };
        g.add_pass("read", GFX)
            .read(t, Access::FragmentSampledRead)
            .read(i, Access::FragmentSampledRead)
            .read(n, Access::FragmentSampledRead);
        g.export_image(
            i,
            ExportState {
                access: Access::ComputeStorageRead,
                queue_family: Some(0),
            },
        );
        g.export_image(
            n,
            ExportState {
                access: Access::ComputeStorageRead,
                queue_family: None,
            },
        );
        let plan = compile(&g, ONE_FAMILY, mode);

        let on_t = barriers_on(&plan, t);
        assert_eq!(layouts(on_t[0]), (L::UNDEFINED, L::GENERAL), "{mode:?}");
        assert!(on_t[1..].iter().all(|b| layouts(b).0 != L::UNDEFINED));

        let on_i = barriers_on(&plan, i);
        assert_eq!(on_i.len(), 3, "{mode:?}:\n{plan}");
        assert_eq!(layouts(on_i[0]), (L::SHADER_READ_ONLY_OPTIMAL, L::GENERAL));
        assert!(
            on_i.iter().all(|b| layouts(b).0 != L::UNDEFINED),
            "{mode:?}: an imported image must never be discarded:\n{plan}"
        );
        // The exported state is where the last barrier leaves it.
        assert_eq!(layouts(on_i[2]).1, L::GENERAL);

        let on_n = barriers_on(&plan, n);
        assert_eq!(layouts(on_n[0]), (L::UNDEFINED, L::GENERAL), "{mode:?}");
        assert!(on_n[1..].iter().all(|b| layouts(b).0 != L::UNDEFINED));
    }
}

/// g1 (graphics) -> c1 (async) -> g2 (graphics) -> c2 (async), sharing
/// transients across the lane classes.
pub(super) fn ping_pong_graph(share: bool) -> (FrameGraph<'static>, [ImageHandle; 3]) {
    let mut g = FrameGraph::new();
    let a = g.create_image("a", desc(1));
    let b = g.create_image("b", desc(1));
    if share {
        g.share_concurrently(a);
        g.share_concurrently(b);
    }
    let out = g.import_image(
        "out",
        imported(desc(1), every_usage(), Access::ComputeSampledRead, 0),
    );
    let a = write_pass(&mut g, "g1", GFX, a, Access::ComputeStorageWrite);
    let b = {
        let mut p = g.add_pass("c1", ASYNC);
        p.read(a, Access::ComputeSampledRead);
        p.write(b, Access::ComputeStorageWrite)
    };
    let out = {
        let mut p = g.add_pass("g2", GFX);
        p.read(b, Access::ComputeSampledRead);
        p.write(out, Access::ComputeStorageWrite)
    };
    read_pass(&mut g, "c2", ASYNC, a, Access::ComputeSampledRead);
    g.export_image(
        out,
        ExportState {
            access: Access::FragmentSampledRead,
            queue_family: Some(0),
        },
    );
    (g, [a, b, out])
}

#[test]
fn one_family_never_transfers_ownership_or_shares_concurrently() {
    for share in [false, true] {
        for mode in MODES {
            let (g, _) = ping_pong_graph(share);
            let plan = compile(&g, ONE_FAMILY, mode);
            assert!(plan.lanes.iter().all(|l| l.family == 0));
            for b in plan.all_barriers() {
                assert!(!b.is_ownership_transfer(), "{mode:?}: {b:?}");
                assert_eq!((b.src_family, b.dst_family), (IGNORED, IGNORED));
            }
            for t in &plan.transients {
                assert!(concurrent_families(t).is_empty(), "{mode:?}: {t:?}");
            }
            if mode != LaneMode::Split {
                assert_eq!(plan.lanes.len(), 1, "{mode:?}");
                assert_eq!(plan.submissions.len(), 1, "{mode:?}:\n{plan}");
                assert!(plan.submissions[0].waits.is_empty());
            }
        }
    }
}

#[test]
fn split_mode_joins_the_two_lanes_with_semaphores() {
    let (g, _) = ping_pong_graph(false);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Split);
    assert_eq!(plan.lanes.len(), 2);
    assert_eq!(plan.lanes[1].class, QueueClass::AsyncCompute);
    assert_eq!(plan.lanes[1].family, 0);
    assert!(plan.lanes[1].same_queue_as_graphics);
    for (name, lane) in [("g1", 0), ("c1", 1), ("g2", 0), ("c2", 1)] {
        assert_eq!(plan.passes[pass_index(&plan, name)].lane, lane, "{name}");
        assert_eq!(plan.submissions[submission_of(&plan, name)].lane, lane);
    }
    // Every consumer waits on its producer on the other lane (c2 through
    // c1, which is earlier on its lane).
    for (consumer, producer) in [("c1", "g1"), ("g2", "c1"), ("c2", "g1")] {
        let (c, p) = (
            submission_of(&plan, consumer),
            submission_of(&plan, producer),
        );
        assert_ne!(c, p);
        assert!(
            starts_after(&plan, c, p),
            "'{consumer}' (submission {c}) does not wait on '{producer}' ({p}):\n{plan}"
        );
    }
    // c1 writes b without any earlier use: a direct semaphore wait, no
    // cross-lane pipeline barrier is possible.
    let c1 = submission_of(&plan, "c1");
    assert!(plan.submissions[c1]
        .waits
        .iter()
        .any(|w| w.submission == submission_of(&plan, "g1")));
}

#[test]
fn a_pass_records_all_its_barriers_in_one_batch() {
    for mode in MODES {
        let mut g = FrameGraph::new();
        let a = g.create_image("a", desc(1));
        let c = g.create_image("c", desc(1));
        let d = g.import_image(
            "depth",
            imported(
                depth_desc(),
                U::SAMPLED | U::DEPTH_STENCIL_ATTACHMENT,
                Access::DepthAttachmentWrite,
                0,
            ),
        );
        let a = write_pass(&mut g, "produce", GFX, a, Access::ComputeStorageWrite);
        let c = {
            let mut p = g.add_pass("combine", GFX);
            p.read(a, Access::ComputeSampledRead)
                .read(d, Access::ComputeSampledRead);
            p.write(c, Access::ComputeStorageWrite)
        };
        let plan = compile(&g, ONE_FAMILY, mode);
        let bs = pass_barriers(&plan, "combine");
        assert_eq!(bs.len(), 3, "{mode:?}:\n{plan}");
        let find = |h: ImageHandle| {
            let v: Vec<&Barrier> = bs.iter().filter(|b| b.resource == h.index()).collect();
            assert_eq!(v.len(), 1, "{mode:?}: one barrier per resource");
            *v[0]
        };
        let ba = find(a);
        assert_eq!(
            image_target(&ba),
            (0, 1, 0, 1, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
        );
        assert_eq!(
            (ba.src_stage, ba.src_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );
        assert_eq!(
            (ba.dst_stage, ba.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
        );

        let bd = find(d);
        assert_eq!(
            image_target(&bd),
            (
                0,
                1,
                0,
                1,
                L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                L::SHADER_READ_ONLY_OPTIMAL
            )
        );
        assert!(bd.src_stage.contains(S::LATE_FRAGMENT_TESTS), "{bd:?}");
        assert!(
            bd.src_access.contains(A::DEPTH_STENCIL_ATTACHMENT_WRITE),
            "{bd:?}"
        );
        assert_eq!(
            (bd.dst_stage, bd.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
        );

        let bc = find(c);
        assert_eq!(image_target(&bc), (0, 1, 0, 1, L::UNDEFINED, L::GENERAL));
        assert_eq!(bc.src_access, A::NONE);
        assert_eq!(
            (bc.dst_stage, bc.dst_access),
            (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
        );

        // Nothing about "combine"'s resources is recorded anywhere else
        // except the producer's own first transition of `a`.
        let elsewhere: Vec<_> = barriers_in_order(&plan)
            .into_iter()
            .filter(|(_, b)| !bs.contains(b))
            .map(|(_, b)| *b)
            .collect();
        assert_eq!(elsewhere.len(), 1, "{mode:?}:\n{plan}");
        assert_eq!(elsewhere[0].resource, a.index());
        assert_eq!(pass_barriers(&plan, "produce"), &elsewhere[..]);
    }
}

#[test]
fn mip_chain_is_tracked_per_subresource() {
    const MIPS: u32 = 4;
    for mode in MODES {
        let mut g = FrameGraph::new();
        let chain = g.create_image("chain", desc(MIPS));
        let mut h = g.add_pass("mip0", GFX).write_range(
            chain,
            Access::ComputeStorageWrite,
            Subresources::mip(0),
        );
        for i in 1..MIPS {
            let mut p = g.add_pass(&format!("down{i}"), GFX);
            p.read_range(h, Access::ComputeSampledRead, Subresources::mip(i - 1));
            h = p.write_range(h, Access::ComputeStorageWrite, Subresources::mip(i));
        }
        read_pass(&mut g, "sample_all", GFX, h, Access::ComputeSampledRead);
        read_pass(&mut g, "storage_all", GFX, h, Access::ComputeStorageRead);
        let plan = compile(&g, ONE_FAMILY, mode);

        let m0 = pass_barriers(&plan, "mip0");
        assert_eq!(m0.len(), 1);
        assert_eq!(image_target(&m0[0]), (0, 1, 0, 1, L::UNDEFINED, L::GENERAL));

        for i in 1..MIPS {
            let bs = pass_barriers(&plan, &format!("down{i}"));
            assert_eq!(bs.len(), 2, "{mode:?} down{i}:\n{plan}");
            let src = bs
                .iter()
                .find(|b| image_target(b).0 == i - 1)
                .expect("barrier on the source mip");
            assert_eq!(
                image_target(src),
                (i - 1, 1, 0, 1, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
            );
            assert_eq!(
                (src.src_stage, src.src_access),
                (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
            );
            assert_eq!(
                (src.dst_stage, src.dst_access),
                (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ)
            );
            let dst = bs
                .iter()
                .find(|b| image_target(b).0 == i)
                .expect("barrier on the written mip");
            assert_eq!(image_target(dst), (i, 1, 0, 1, L::UNDEFINED, L::GENERAL));
            assert_eq!(
                (dst.dst_stage, dst.dst_access),
                (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE)
            );
        }

        // Mips 0..3 are already sampled-readable; only the last needs work.
        let s = pass_barriers(&plan, "sample_all");
        assert_eq!(s.len(), 1, "{mode:?}:\n{plan}");
        assert_eq!(
            image_target(&s[0]),
            (MIPS - 1, 1, 0, 1, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
        );
        // All mips move together and merge into one range.
        let st = pass_barriers(&plan, "storage_all");
        assert_eq!(st.len(), 1, "{mode:?}:\n{plan}");
        assert_eq!(
            image_target(&st[0]),
            (0, MIPS, 0, 1, L::SHADER_READ_ONLY_OPTIMAL, L::GENERAL)
        );
        assert_eq!(st[0].src_access, A::NONE, "read -> read transition");
    }
}

#[test]
fn layers_are_tracked_and_merged() {
    let mut g = FrameGraph::new();
    let arr = g.create_image("arr", desc(2).with_layers(3));
    let h = g.add_pass("layer1", GFX).write_range(
        arr,
        Access::ComputeStorageWrite,
        Subresources::layer(1),
    );
    let h = g.add_pass("rest", GFX).write_range(
        h,
        Access::ComputeStorageWrite,
        Subresources {
            base_mip: 0,
            mip_count: 2,
            base_layer: 0,
            layer_count: 1,
        },
    );
    let h =
        g.add_pass("last", GFX)
            .write_range(h, Access::ComputeStorageWrite, Subresources::layer(2));
    read_pass(&mut g, "all", GFX, h, Access::ComputeSampledRead);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Single);
    assert_eq!(
        image_target(&pass_barriers(&plan, "layer1")[0]),
        (0, 2, 1, 1, L::UNDEFINED, L::GENERAL)
    );
    let all = pass_barriers(&plan, "all");
    assert_eq!(
        all.len(),
        1,
        "one rectangle covers 2 mips x 3 layers:\n{plan}"
    );
    assert_eq!(
        image_target(&all[0]),
        (0, 2, 0, 3, L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
    );
}
