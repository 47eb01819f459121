//! Plans as text, and their snapshots.

use super::*;

#[test]
fn plans_print_every_pass_under_its_lane() {
    let (g, _) = two_family_graph();
    let plan = compile(&g, TWO_FAMILIES, LaneMode::Auto);
    let text = plan.to_string();
    assert!(text.starts_with("plan: 2 lane(s), 2 pass(es)"), "{text}");
    assert!(text.contains("lane 0: Graphics, family 0"), "{text}");
    assert!(text.contains("lane 1: AsyncCompute, family 1"), "{text}");
    assert!(text.contains("family 0 -> 1"), "{text}");
    assert!(text.contains("family 1 -> 0"), "{text}");
    assert!(text.contains("transient image 'ao'"), "{text}");
    let mut lane = None;
    let mut found = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("submission ") {
            let l = rest.split("on lane ").nth(1).expect("lane in header");
            lane = Some(
                l.split(',')
                    .next()
                    .unwrap()
                    .trim()
                    .parse::<usize>()
                    .unwrap(),
            );
        } else if let Some(rest) = line.strip_prefix("pass '") {
            let name = rest.split('\'').next().unwrap();
            found.push((name.to_owned(), lane.expect("pass before any submission")));
        }
    }
    let want: Vec<(String, usize)> = plan
        .passes
        .iter()
        .map(|p| (p.name.clone(), p.lane))
        .collect();
    found.sort();
    let mut want_sorted = want.clone();
    want_sorted.sort();
    assert_eq!(found, want_sorted, "{text}");
    assert!(want.contains(&("ao".to_owned(), 1)) && want.contains(&("compose".to_owned(), 0)));

    let (g, _) = ping_pong_graph(false);
    let text = compile(&g, ONE_FAMILY, LaneMode::Split).to_string();
    assert!(
        text.contains("lane 1: AsyncCompute, family 0, same queue as lane 0"),
        "{text}"
    );
    for name in ["g1", "c1", "g2", "c2"] {
        assert!(text.contains(&format!("pass '{name}'")), "{text}");
    }
}

/// Every access a pass can declare, the attachment and host ones included,
/// so declarations that do not fit the resource are exercised too; the
/// property draws its tame accesses from the first five.
pub(super) const ANY_ACCESS: [Access; 12] = [
    Access::Nothing,
    Access::ComputeSampledRead,
    Access::ComputeStorageRead,
    Access::ComputeStorageWrite,
    Access::ComputeStorageReadWrite,
    Access::FragmentSampledRead,
    Access::ColorAttachmentWrite,
    Access::DepthAttachmentWrite,
    Access::TransferSrc,
    Access::TransferDst,
    Access::General,
    Access::Present,
];

/// One use in a pass: handle pick, access index, write, (base mip, mip
/// count, base layer, layer count).
type HostileUse = (usize, usize, bool, (u32, u32, u32, u32));

/// One step of a hostile declaration sequence. Handle picks index a pool
/// that holds every version ever returned plus handles of another graph,
/// so stale and foreign handles come up often.
#[derive(Debug, Clone)]
pub(super) enum HostileOp {
    Create {
        extent: (u32, u32),
        mips: u32,
        layers: u32,
        format: usize,
    },
    Import {
        usage: u32,
        current: usize,
        family: u32,
    },
    Pass {
        async_lane: bool,
        uses: Vec<HostileUse>,
        after: Option<usize>,
    },
    Export {
        pick: usize,
        access: usize,
        family: Option<u32>,
    },
    Share(usize),
}

pub(super) fn hostile_ops() -> impl Strategy<Value = Vec<HostileOp>> {
    // Mostly plausible values, so that many graphs compile and reach the
    // checker, with zero extents, missing mips and odd ranges mixed in.
    let count = prop_oneof![4 => Just(u32::MAX), 1 => 0u32..4];
    let base = prop_oneof![4 => Just(0u32), 1 => 0u32..5];
    let range = (base.clone(), count.clone(), base, count);
    let size = prop_oneof![40 => 1u32..3, 1 => Just(0u32)];
    let family = prop_oneof![20 => Just(0u32), 1 => Just(1), 1 => Just(9), 1 => Just(IGNORED)];
    let create = (
        (size.clone(), size),
        prop_oneof![20 => 1u32..3, 1 => 0u32..7],
        prop_oneof![20 => Just(1u32), 1 => 0u32..3],
        prop_oneof![6 => Just(0usize), 1 => 0usize..3],
    )
        .prop_map(|(extent, mips, layers, format)| HostileOp::Create {
            extent,
            mips,
            layers,
            format,
        });
    let import = (
        prop_oneof![3 => Just(u32::MAX), 1 => any::<u32>()],
        prop_oneof![3 => 0usize..3, 1 => 0..ANY_ACCESS.len()],
        family,
    )
        .prop_map(|(usage, current, family)| HostileOp::Import {
            usage,
            current,
            family,
        });
    let access = prop_oneof![6 => 1usize..5, 1 => 0..ANY_ACCESS.len()];
    let pass = (
        any::<bool>(),
        proptest::collection::vec((0usize..64, access, any::<bool>(), range), 0..5),
        proptest::option::of(0usize..16),
    )
        .prop_map(|(async_lane, uses, after)| HostileOp::Pass {
            async_lane,
            uses,
            after,
        });
    let export = (
        0usize..64,
        0..ANY_ACCESS.len(),
        proptest::option::of(prop_oneof![Just(0u32), Just(1), Just(IGNORED)]),
    )
        .prop_map(|(pick, access, family)| HostileOp::Export {
            pick,
            access,
            family,
        });
    let first = create.clone();
    let op = prop_oneof![
        3 => create,
        3 => import,
        4 => pass,
        1 => export,
        1 => (0usize..64).prop_map(HostileOp::Share),
    ];
    // A graph that starts with a resource of its own, so that not every
    // sequence fails on its first use.
    (first, proptest::collection::vec(op, 0..13)).prop_map(|(first, mut rest)| {
        rest.insert(0, first);
        rest
    })
}

/// `hostile` false tames every choice into a valid declaration (the
/// checker then sees many real plans); true keeps each as generated.
pub(super) fn hostile_graph(hostile: bool, ops: &[HostileOp]) -> FrameGraph<'static> {
    const FORMATS: [vk::Format; 3] = [COLOR, vk::Format::D32_SFLOAT, vk::Format::R8G8B8A8_UNORM];
    let mut other = FrameGraph::new();
    let mut pool = vec![
        other.create_image("foreign", ImageDesc::new_2d(4, 4, COLOR)),
        other.import_image(
            "foreign import",
            imported(
                ImageDesc::new_2d(4, 4, COLOR),
                every_usage(),
                Access::Nothing,
                0,
            ),
        ),
    ];
    let mut g = FrameGraph::new();
    let mut passes = Vec::new();
    // The newest version of each local resource, by resource index.
    let mut newest: Vec<ImageHandle> = Vec::new();
    // Resources whose contents are defined (imported, or written by a pass).
    let mut defined = std::collections::HashSet::new();
    // Resources imported into `g` (the only ones a tame export may name).
    let mut imports = std::collections::HashSet::new();
    for (n, op) in ops.iter().enumerate() {
        let pick = |pool: &Vec<ImageHandle>, newest: &Vec<ImageHandle>, i: usize| {
            if (!hostile || i % 16 != 0) && !newest.is_empty() {
                newest[i % newest.len()]
            } else {
                pool[i % pool.len()]
            }
        };
        match op {
            HostileOp::Create {
                extent,
                mips,
                layers,
                format,
            } => {
                let (extent, mips, layers, format) = if hostile {
                    (*extent, *mips, *layers, *format)
                } else {
                    (
                        (extent.0.max(1), extent.1.max(1)),
                        (*mips).clamp(1, 2),
                        1,
                        0,
                    )
                };
                let d = ImageDesc::new_2d(extent.0 * 4, extent.1 * 4, FORMATS[format])
                    .with_mips(mips)
                    .with_layers(layers);
                let h = g.create_image(&format!("t{n}"), d);
                pool.push(h);
                newest.push(h);
            }
            HostileOp::Import {
                usage,
                current,
                family,
            } => {
                let d = ImageDesc::new_2d(8, 8, COLOR).with_mips(2);
                let i = if hostile {
                    imported(d, U::from_raw(*usage), ANY_ACCESS[*current], *family)
                } else {
                    imported(d, every_usage(), ANY_ACCESS[*current % 3], 0)
                };
                let h = g.import_image(&format!("i{n}"), i);
                defined.insert(h.index());
                imports.insert(h.index());
                pool.push(h);
                newest.push(h);
            }
            HostileOp::Pass {
                async_lane,
                uses,
                after,
            } => {
                let mut p = g.add_pass(&format!("p{n}"), if *async_lane { ASYNC } else { GFX });
                if let Some(a) = after {
                    // Itself, or an earlier pass.
                    if passes.is_empty() || (hostile && *a == 0) {
                        if hostile {
                            let id = p.id();
                            p.after(id);
                        }
                    } else {
                        p.after(passes[*a % passes.len()]);
                    }
                }
                passes.push(p.id());
                let mut used = std::collections::HashSet::new();
                for &(h, access, write, (base_mip, mip_count, base_layer, layer_count)) in uses {
                    let h = pick(&pool, &newest, h);
                    if !hostile && !used.insert(h.index()) {
                        continue;
                    }
                    let undefined = !hostile && !defined.contains(&h.index());
                    let write = write || undefined;
                    // Most uses take an access of the right kind for the call;
                    // the first use of a transient writes without reading.
                    let tamed = match (hostile, undefined) {
                        (true, _) => access,
                        (false, true) => 1,
                        (false, false) => 1 + access % 4,
                    };
                    let access = match (tamed, write) {
                        (1..=4, true) => [3, 4, 6, 9][tamed - 1],
                        (1..=4, false) => [1, 2, 5, 8][tamed - 1],
                        _ => tamed,
                    };
                    let range = if hostile {
                        Subresources {
                            base_mip,
                            mip_count,
                            base_layer,
                            layer_count,
                        }
                    } else {
                        Subresources::ALL
                    };
                    if write {
                        let v = p.write_range(h, ANY_ACCESS[access], range);
                        defined.insert(v.index());
                        pool.push(v);
                        if let Some(slot) = newest.iter_mut().find(|o| o.index() == v.index()) {
                            *slot = v;
                        }
                    } else {
                        p.read_range(h, ANY_ACCESS[access], range);
                    }
                }
            }
            HostileOp::Export {
                pick: i,
                access,
                family,
            } => {
                let h = pick(&pool, &newest, *i);
                let imported = imports.contains(&h.index());
                if hostile {
                    let state = ExportState {
                        access: ANY_ACCESS[*access],
                        queue_family: *family,
                    };
                    g.export_image(h, state);
                } else if imported {
                    let state = ExportState {
                        access: EXPORT_STATES[*access % EXPORT_STATES.len()],
                        queue_family: family.map(|_| 0),
                    };
                    g.export_image(h, state);
                }
            }
            HostileOp::Share(i) => {
                if hostile {
                    let h = pick(&pool, &newest, *i);
                    g.share_concurrently(h);
                }
            }
        }
    }
    g
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Whatever is declared, compile answers Ok or a GraphError (a panic
    /// fails the case), and every plan it accepts passes the replay checker.
    #[test]
    fn hostile_declarations_never_panic_and_accepted_plans_are_sound(hostile in any::<bool>(), ops in hostile_ops()) {
        let graph = hostile_graph(hostile, &ops);
        for (queues, mode, _) in SETUPS {
            if let Ok(plan) = graph.compile(&queues, mode) {
                let problems = check_plan(&graph, &plan);
                prop_assert!(problems.is_empty(), "{:?}:\n{}\n{}", mode, problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("\n"), plan);
            }
        }
    }
}

/// The hostile sequences must reach the checker often, or the property
/// above would hold vacuously. Runs after it in the same binary only by
/// chance, so it runs its own sample.
#[test]
fn hostile_declarations_often_compile() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = hostile_ops();
    let (mut tame_with_passes, mut hostile_refused) = (0, 0);
    for _ in 0..500 {
        let ops = strategy.new_tree(&mut runner).unwrap().current();
        let has_pass = ops
            .iter()
            .any(|o| matches!(o, HostileOp::Pass { uses, .. } if !uses.is_empty()));
        let tame = hostile_graph(false, &ops).compile(&ONE_FAMILY, LaneMode::Single);
        if has_pass && tame.as_ref().is_ok_and(|p| !p.passes.is_empty()) {
            tame_with_passes += 1;
        }
        hostile_refused += usize::from(
            hostile_graph(true, &ops)
                .compile(&ONE_FAMILY, LaneMode::Single)
                .is_err(),
        );
    }
    assert!(
        tame_with_passes >= 200 && hostile_refused >= 200,
        "of 500: {tame_with_passes} tame plans with passes, {hostile_refused} hostile graphs refused"
    );
}
