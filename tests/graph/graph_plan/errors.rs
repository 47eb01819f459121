//! What `compile` refuses, by name, instead of panicking.

use super::*;

/// A pass "reader" reading `t` (named "t") is refused as a read before
/// any write.
fn assert_reader_reads_before_any_write(mut g: FrameGraph<'_>, t: ImageHandle) {
    read_pass(&mut g, "reader", GFX, t, Access::ComputeSampledRead);
    assert_eq!(
        graph_error(&g),
        GraphError::ReadBeforeWrite {
            pass: "reader".into(),
            resource: "t".into()
        }
    );
}

#[test]
fn reading_a_never_written_transient_is_an_error() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    assert_reader_reads_before_any_write(g, t);
}

#[test]
fn reading_a_never_written_mip_is_an_error() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(3));
    let t =
        g.add_pass("mip0", GFX)
            .write_range(t, Access::ComputeStorageWrite, Subresources::mip(0));
    assert_reader_reads_before_any_write(g, t);
}

#[test]
fn a_cycle_through_after_is_an_error() {
    let mut g = FrameGraph::new();
    {
        let mut p = g.add_pass("selfish", GFX);
        let me = p.id();
        p.after(me);
    }
    assert!(matches!(graph_error(&g), GraphError::Cycle(s) if s.contains("selfish")));

    // A data edge one way and an `after` the other way. A forward PassId can
    // only come from elsewhere; ids are plain indices.
    let forward = {
        let mut other = FrameGraph::new();
        other.add_pass("x", GFX);
        let id = other.add_pass("y", GFX).id();
        id
    };
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let t = g
        .add_pass("first", GFX)
        .after(forward)
        .write(t, Access::ComputeStorageWrite);
    read_pass(&mut g, "second", GFX, t, Access::ComputeSampledRead);
    assert!(matches!(graph_error(&g), GraphError::Cycle(_)));

    // An `after` naming no pass at all.
    let mut g = FrameGraph::new();
    g.add_pass("lonely", GFX).after(forward);
    assert!(matches!(graph_error(&g), GraphError::Cycle(s) if s.contains("unknown")));
}

#[test]
fn a_handle_from_another_graph_is_an_error() {
    let mut other = FrameGraph::new();
    let _pad = other.create_image("pad", desc(1));
    let foreign = other.create_image("foreign", desc(1));
    let mut g = FrameGraph::new();
    let _own = g.create_image("own", desc(1));
    let _own2 = g.create_image("own2", desc(1));
    let _ = write_pass(&mut g, "user", GFX, foreign, Access::ComputeStorageWrite);
    assert_eq!(
        graph_error(&g),
        GraphError::ForeignHandle {
            pass: "user".into(),
            index: foreign.index()
        }
    );
    // Exporting one is caught too.
    let mut g = FrameGraph::new();
    g.export_image(
        foreign,
        ExportState {
            access: Access::General,
            queue_family: None,
        },
    );
    assert!(matches!(graph_error(&g), GraphError::ForeignHandle { .. }));
}

#[test]
fn formats_that_cannot_be_storage_images_are_errors() {
    for format in [vk::Format::D32_SFLOAT, vk::Format::R8G8B8_SRGB] {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", ImageDesc::new_2d(8, 8, format));
        let _ = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
        match graph_error(&g) {
            GraphError::FormatUsage {
                pass,
                resource,
                format: f,
                access,
                ..
            } => {
                assert_eq!((pass.as_str(), resource.as_str()), ("w", "t"));
                assert_eq!((f, access), (format, Access::ComputeStorageWrite));
            }
            other => panic!("{format:?}: expected FormatUsage, got {other:?}"),
        }
    }
    // A colour format as a depth attachment.
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let _ = write_pass(&mut g, "w", GFX, t, Access::DepthAttachmentWrite);
    assert!(matches!(graph_error(&g), GraphError::FormatUsage { .. }));
}

#[test]
fn zero_extents_are_errors() {
    for d in [
        ImageDesc::new_2d(0, 16, COLOR),
        ImageDesc::new_2d(16, 0, COLOR),
        desc(0),
        desc(1).with_layers(0),
    ] {
        let mut g = FrameGraph::new();
        let t = g.create_image("zero", d);
        let _ = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
        assert!(
            matches!(graph_error(&g), GraphError::ZeroExtent { resource, .. } if resource == "zero"),
            "{d:?}"
        );
    }
}

#[test]
fn impossible_image_descriptions_are_errors_before_compile_models_them() {
    // Each would have the compiler keep state for every subresource (the
    // huge ones panicked with "capacity overflow" or aborted allocating
    // hundreds of gigabytes), or hand Vulkan an image no device can make.
    let huge = ImageDesc::new_2d(u32::MAX, u32::MAX, COLOR);
    let cases: [(&str, ImageDesc, &str, bool); 7] = [
        ("huge import", huge, "extent.width", true),
        (
            "layer import",
            desc(1).with_layers(u32::MAX),
            "array_layers",
            true,
        ),
        (
            "mips and layers",
            ImageDesc::new_2d(1 << 16, 1 << 16, COLOR)
                .with_mips(17)
                .with_layers(1 << 20),
            "array_layers",
            true,
        ),
        (
            "long chain",
            ImageDesc::new_2d(16, 16, COLOR).with_mips(32),
            "mip_levels",
            false,
        ),
        (
            "layered 3d",
            ImageDesc {
                extent: vk::Extent3D {
                    width: 8,
                    height: 8,
                    depth: 8,
                },
                ..desc(1)
            }
            .with_layers(2),
            "array_layers",
            false,
        ),
        (
            "no format",
            ImageDesc::new_2d(16, 16, vk::Format::UNDEFINED),
            "format",
            false,
        ),
        (
            "deep 3d",
            ImageDesc {
                extent: vk::Extent3D {
                    width: 8,
                    height: 8,
                    depth: 1 << 20,
                },
                ..desc(1)
            },
            "extent.depth",
            false,
        ),
    ];
    for (name, d, field, import) in cases {
        let mut g = FrameGraph::new();
        let h = if import {
            g.import_image(
                name,
                imported(d, every_usage(), Access::ComputeSampledRead, 0),
            )
        } else {
            g.create_image(name, d)
        };
        let _ = write_pass(&mut g, "w", GFX, h, Access::ComputeStorageWrite);
        match graph_error(&g) {
            GraphError::ImpossibleImage { resource, problem } => {
                assert_eq!(resource, name);
                assert_eq!(problem.field, field, "{name}: {problem}");
                let text = problem.to_string();
                assert!(
                    text.contains(&problem.value) && !problem.fix.is_empty(),
                    "{text}"
                );
            }
            other => panic!("{name}: expected ImpossibleImage, got {other}"),
        }
    }
    // The largest images real devices make still compile.
    let mut g = FrameGraph::new();
    let big = ImageDesc::new_2d(32768, 32768, COLOR)
        .with_mips(16)
        .with_layers(8192);
    let i = g.import_image(
        "big",
        imported(big, every_usage(), Access::ComputeSampledRead, 0),
    );
    let _ = write_pass(&mut g, "w", GFX, i, Access::ComputeStorageWrite);
    g.compile(&ONE_FAMILY, LaneMode::Single).unwrap();
}

#[test]
fn the_checker_notices_a_narrowed_wait_stage() {
    let (g, _) = ping_pong_graph(false);
    let plan = compile(&g, ONE_FAMILY, LaneMode::Split);
    let c1 = submission_of(&plan, "c1");
    assert!(!plan.submissions[c1].waits.is_empty());
    let with_wait_stage = |stage: S| {
        let mut p = plan.clone();
        for w in &mut p.submissions[c1].waits {
            w.stage = stage;
        }
        check_plan(&g, &p)
    };
    // c1 reads g1's write in its compute shader: a wait that holds back
    // only copies leaves that read racing the write.
    let problems = with_wait_stage(S::COPY);
    assert!(
        problems
            .iter()
            .any(|p| p.message.contains("c1") && p.kind == FindingKind::Hazard),
        "{problems:?}"
    );
    // The stage the read runs in, or TOP_OF_PIPE (every stage, in a wait's
    // second scope), is enough.
    for stage in [S::COMPUTE_SHADER, S::TOP_OF_PIPE, S::ALL_COMMANDS] {
        let problems = with_wait_stage(stage);
        assert!(problems.is_empty(), "{stage:?}: {problems:?}");
    }
    // BOTTOM_OF_PIPE in a second scope is no stage at all.
    let problems = with_wait_stage(S::BOTTOM_OF_PIPE);
    assert!(
        problems
            .iter()
            .any(|p| p.message.contains("c1") && p.kind == FindingKind::Hazard),
        "{problems:?}"
    );
    // The classic race: a layout transition whose first scope is
    // TOP_OF_PIPE (no stage) is not ordered after the semaphore wait, even
    // one at ALL_COMMANDS.
    let c1 = pass_index(&plan, "c1");
    let t = plan.passes[c1]
        .barriers
        .iter()
        .position(|b| b.is_layout_transition())
        .expect("c1 transitions g1's image for its read");
    let mut racing = plan.clone();
    racing.passes[c1].barriers[t].src_stage = S::TOP_OF_PIPE;
    let problems = check_plan(&g, &racing);
    assert!(
        problems.iter().any(|p| p.kind == FindingKind::Hazard),
        "{problems:?}"
    );
}

#[test]
fn the_checker_notices_graphics_stages_on_the_compute_family() {
    let (g, _) = two_family_graph();
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    let on_compute = |si: usize| plan.lanes[plan.submissions[si].lane].family == 1;
    let si = (0..plan.submissions.len())
        .find(|&si| on_compute(si) && !plan.submissions[si].end_barriers.is_empty())
        .expect("the compute lane releases the AO image at its end");
    let mut widened = plan.clone();
    widened.submissions[si].end_barriers[0].dst_stage |= S::FRAGMENT_SHADER;
    let problems = check_plan(&g, &widened);
    assert!(
        problems
            .iter()
            .any(|p| p.kind == FindingKind::UnsupportedStage),
        "{problems:?}"
    );
    // The same widening on the graphics family is legal there.
    let gi = (0..plan.submissions.len())
        .find(|&si| !on_compute(si) && !plan.submissions[si].waits.is_empty())
        .expect("the graphics lane waits for the compute lane");
    let mut graphics = plan.clone();
    graphics.submissions[gi].waits[0].stage |= S::FRAGMENT_SHADER;
    assert!(check_plan(&g, &graphics).is_empty());
    // A wait on the compute family at a fragment stage is not.
    let ci = (0..plan.submissions.len())
        .find(|&si| on_compute(si) && !plan.submissions[si].waits.is_empty())
        .expect("the compute lane waits for the entry submission");
    let mut wait = plan.clone();
    wait.submissions[ci].waits[0].stage = S::FRAGMENT_SHADER;
    let problems = check_plan(&g, &wait);
    assert!(
        problems
            .iter()
            .any(|p| p.kind == FindingKind::UnsupportedStage),
        "{problems:?}"
    );
}

#[test]
fn a_stale_handle_is_an_error() {
    let mut g = FrameGraph::new();
    let v0 = g.create_image("t", desc(1));
    let v1 = write_pass(&mut g, "w", GFX, v0, Access::ComputeStorageWrite);
    assert_eq!((v0.version(), v1.version()), (0, 1));
    assert_eq!(v0.index(), v1.index());
    read_pass(&mut g, "late", GFX, v0, Access::ComputeSampledRead);
    assert_eq!(
        graph_error(&g),
        GraphError::StaleHandle {
            pass: "late".into(),
            resource: "t".into(),
            used: 0,
            current: 1
        }
    );
}

#[test]
fn an_import_lacking_a_usage_is_an_error() {
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "sampled_only",
        imported(desc(1), U::SAMPLED, Access::ComputeSampledRead, 0),
    );
    read_pass(&mut g, "ok", GFX, i, Access::ComputeSampledRead);
    let _ = write_pass(&mut g, "bad", GFX, i, Access::ComputeStorageWrite);
    match graph_error(&g) {
        GraphError::BadAccess {
            pass,
            resource,
            access,
            ..
        } => {
            assert_eq!((pass.as_str(), resource.as_str()), ("bad", "sampled_only"));
            assert_eq!(access, Access::ComputeStorageWrite);
        }
        other => panic!("expected BadAccess, got {other:?}"),
    }
}

/// An import's claimed `current` state is checked against its usage and
/// format at compile, before any barrier is built from it: depth
/// attachment state on an image without that usage (what the crate's own
/// example once claimed) or with a colour format, and a storage state on
/// a sampled-only image.
#[test]
fn an_import_claiming_a_state_it_was_not_created_for_is_refused() {
    let depth_desc = ImageDesc::new_2d(8, 8, vk::Format::D32_SFLOAT);
    for (claimed_desc, usage, current, missing) in [
        (
            depth_desc,
            U::SAMPLED | U::TRANSFER_DST,
            Access::DepthAttachmentWrite,
            "DEPTH_STENCIL_ATTACHMENT",
        ),
        (
            desc(1),
            every_usage(),
            Access::DepthAttachmentWrite,
            "a depth format",
        ),
        (desc(1), U::SAMPLED, Access::ComputeStorageWrite, "STORAGE"),
    ] {
        let mut g = FrameGraph::new();
        let i = g.import_image("claimed", imported(claimed_desc, usage, current, 0));
        read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
        match graph_error(&g) {
            e @ GraphError::ImportedStateUnsupported { .. } => {
                let text = e.to_string();
                assert!(
                    text.contains("'claimed'")
                        && text.contains(&format!("{current:?}"))
                        && text.contains(missing),
                    "{text}"
                );
            }
            other => panic!("expected ImportedStateUnsupported, got {other:?}"),
        }
    }
    // The same claims on images made for them compile.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "depth",
        imported(
            depth_desc,
            U::SAMPLED | U::DEPTH_STENCIL_ATTACHMENT,
            Access::DepthAttachmentWrite,
            0,
        ),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
    g.compile(&ONE_FAMILY, LaneMode::Single).unwrap();
}

#[test]
fn misdeclared_accesses_are_errors() {
    // A write access passed to read(), and Nothing as a pass access.
    for access in [Access::ComputeStorageWrite, Access::Nothing] {
        let mut g = FrameGraph::new();
        let i = sampled_import(&mut g, 0);
        read_pass(&mut g, "r", GFX, i, access);
        assert!(
            matches!(graph_error(&g), GraphError::BadAccess { .. }),
            "{access:?}"
        );
    }
    // A graphics-pipeline access on the async lane.
    let mut g = FrameGraph::new();
    let i = sampled_import(&mut g, 0);
    read_pass(&mut g, "r", ASYNC, i, Access::FragmentSampledRead);
    assert!(matches!(
        g.compile(&ONE_FAMILY, LaneMode::Split),
        Err(vkao::Error::Graph(GraphError::BadAccess { .. }))
    ));
    // Exporting to Nothing (UNDEFINED), or to a layout the usage forbids.
    for (usage, access, says) in [
        (every_usage(), Access::Nothing, "Nothing is no state"),
        (
            U::STORAGE,
            Access::ComputeSampledRead,
            "lacks the usage flag",
        ),
    ] {
        let mut g = FrameGraph::new();
        let i = g.import_image("i", imported(desc(1), usage, Access::ComputeStorageRead, 0));
        g.export_image(
            i,
            ExportState {
                access,
                queue_family: None,
            },
        );
        let e = graph_error(&g);
        assert!(
            matches!(e, GraphError::BadAccess { .. }) && e.to_string().contains(says),
            "{e}"
        );
    }
    // Exporting a transient.
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(1));
    let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
    g.export_image(
        t,
        ExportState {
            access: Access::ComputeSampledRead,
            queue_family: None,
        },
    );
    assert!(matches!(graph_error(&g), GraphError::BadAccess { .. }));
}

#[test]
fn one_subresource_in_two_layouts_in_one_pass_is_an_error() {
    let mut g = FrameGraph::new();
    let t = g.create_image("t", desc(2));
    let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
    {
        let mut p = g.add_pass("both", GFX);
        p.read(t, Access::ComputeSampledRead);
        let _ = p.write_range(t, Access::ComputeStorageWrite, Subresources::mip(1));
    }
    assert!(
        matches!(graph_error(&g), GraphError::BadAccess { ref pass, .. } if pass == "both"),
        "{:?}",
        g.compile(&ONE_FAMILY, LaneMode::Single)
    );
}

#[test]
fn subresources_out_of_range_are_errors() {
    for range in [
        Subresources::mip(4),
        Subresources {
            base_mip: 2,
            mip_count: 3,
            ..Subresources::ALL
        },
        Subresources::layer(1),
        Subresources {
            mip_count: 0,
            ..Subresources::ALL
        },
    ] {
        let mut g = FrameGraph::new();
        let t = g.create_image("t", desc(4));
        let t = write_pass(&mut g, "w", GFX, t, Access::ComputeStorageWrite);
        g.add_pass("r", GFX)
            .read_range(t, Access::ComputeSampledRead, range);
        match graph_error(&g) {
            GraphError::SubresourceOutOfRange {
                pass, mips, layers, ..
            } => assert_eq!((pass.as_str(), mips, layers), ("r", 4, 1)),
            other => panic!("{range:?}: expected SubresourceOutOfRange, got {other:?}"),
        }
    }
}

#[test]
fn a_graphics_access_claimed_on_the_compute_family_is_an_error() {
    // The release vkao would record for it names fragment stages on a
    // compute-only queue (the plan checker found this on random graphs).
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "lit",
        imported(desc(1), every_usage(), Access::FragmentSampledRead, 1),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
    match g.compile(&TWO_FAMILIES, LaneMode::Auto) {
        Err(vkao::Error::Graph(GraphError::GraphicsAccessOnComputeFamily {
            resource,
            family,
            ..
        })) => {
            assert_eq!((resource.as_str(), family), ("lit", 1));
        }
        other => panic!("expected GraphicsAccessOnComputeFamily, got {other:?}"),
    }
    // The same access claimed on the graphics family compiles.
    let mut g = FrameGraph::new();
    let i = g.import_image(
        "lit",
        imported(desc(1), every_usage(), Access::FragmentSampledRead, 0),
    );
    read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
    compile(&g, TWO_FAMILIES, LaneMode::Auto);
}

#[test]
fn an_import_on_an_unknown_family_is_an_error() {
    let mut g = FrameGraph::new();
    let i = sampled_import(&mut g, 5);
    read_pass(&mut g, "r", GFX, i, Access::ComputeSampledRead);
    assert!(matches!(
        graph_error(&g),
        GraphError::UnknownQueueFamily { family: 5, .. }
    ));
}
