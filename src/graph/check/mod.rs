//! An independent replay of a plan: it executes the plan's barriers and
//! semaphore waits on a model of Vulkan's rules and checks that every access
//! sees the layout it needs and is ordered after the write it depends on (and
//! every write after the reads before it), that EXCLUSIVE resources are only
//! touched by the family that owns them (ownership moves by matched release /
//! acquire pairs), that defined contents are never discarded and undefined
//! ones never read, and that exports end in the state they ask for. A pass's
//! accesses are taken to happen together. The compiler and this checker are
//! written separately so that one can catch the other's mistakes.

use super::builder::FrameGraph;
use super::plan::{Barrier, BarrierTarget, Plan, Transient};
use super::resource::ResourceKind;
use crate::base::COMPUTE_QUEUE_STAGES;
use crate::base::{Access, Subresources};
use ash::vk;
use std::collections::{BTreeMap, BTreeSet};

type S = vk::PipelineStageFlags2;
type A = vk::AccessFlags2;

#[derive(Debug, Clone, Copy)]
struct Event {
    /// Submission, or `None` for the caller's use before the frame.
    submission: Option<usize>,
    lane: usize,
    stage: S,
    access: A,
    /// Stages on `lane` whose later commands are ordered after this event.
    chain: S,
    /// Accesses on `lane` that see this event's writes.
    visible: A,
}

impl Event {
    fn apply(&mut self, b: &Barrier, lane: usize) {
        if self.lane != lane {
            return;
        }
        if first_scope(b.src_stage).intersects(self.stage | self.chain) {
            self.chain |= second_scope(b.dst_stage);
            if self.access.is_empty()
                || b.src_access.contains(self.access)
                || !self.visible.is_empty()
            {
                self.visible |= b.dst_access;
            }
        }
    }
}

/// Every stage, as ALL_COMMANDS means.
const ALL_STAGES: S = S::from_raw(!0);

/// The stages a first synchronization scope covers: ALL_COMMANDS and
/// BOTTOM_OF_PIPE mean every stage there, TOP_OF_PIPE means none.
mod barrier;
mod findings;
mod memory;

pub use findings::{Finding, FindingKind};

use barrier::*;

fn first_scope(s: S) -> S {
    let all = s.intersects(S::ALL_COMMANDS | S::BOTTOM_OF_PIPE);
    (if all { ALL_STAGES } else { s }) & !S::TOP_OF_PIPE
}

/// The stages a second synchronization scope covers (of a barrier or a
/// semaphore wait): ALL_COMMANDS and TOP_OF_PIPE mean every stage there,
/// BOTTOM_OF_PIPE means none.
fn second_scope(s: S) -> S {
    let all = s.intersects(S::ALL_COMMANDS | S::TOP_OF_PIPE);
    (if all { ALL_STAGES } else { s }) & !S::BOTTOM_OF_PIPE
}

#[derive(Debug, Clone)]
struct Sub {
    layout: vk::ImageLayout,
    write: Option<Event>,
    reads: Vec<Event>,
    /// A release seen but not yet acquired: (families, layouts, submission).
    released: Option<(u32, u32, vk::ImageLayout, vk::ImageLayout, usize)>,
    /// Whether the contents are defined (something wrote them).
    defined: bool,
    /// The family that owns an EXCLUSIVE resource with defined contents.
    owner: Option<u32>,
}

/// How a resource is shared between queue families.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Sharing {
    /// One family at a time; crossing needs a release / acquire pair.
    Exclusive,
    /// CONCURRENT between these families (`None`: any, as the caller said).
    Concurrent(Option<Vec<u32>>),
}

/// Replays `plan` against the declarations in `graph` and returns every
/// violation found (empty means the plan is sound under the model).
pub fn check_plan(graph: &FrameGraph<'_>, plan: &Plan) -> Vec<Finding> {
    let mut problems = Vec::new();
    if plan.graph_id != graph.id {
        problems.push(Finding::new(
            FindingKind::Structure,
            "plan was compiled from another graph".to_owned(),
        ));
        return problems;
    }
    if !graph.errors.is_empty() {
        // No plan compiles from such a graph, and its declarations may be
        // too large to model (a garbage mip x layer count).
        problems.extend(
            graph
                .errors
                .iter()
                .map(|e| Finding::new(FindingKind::Declaration, e.to_string())),
        );
        return problems;
    }
    // Transients are CONCURRENT when the plan creates them so; imports when
    // the caller says so (QUEUE_FAMILY_IGNORED or share_concurrently).
    let sharing: Vec<Sharing> = graph
        .resources
        .iter()
        .enumerate()
        .map(|(ri, r)| match r.initial_family() {
            None => match plan.transients.iter().find(|t| t.resource() == ri as u32) {
                Some(Transient::Image {
                    concurrent_families,
                    ..
                })
                | Some(Transient::Buffer {
                    concurrent_families,
                    ..
                }) if !concurrent_families.is_empty() => {
                    Sharing::Concurrent(Some(concurrent_families.clone()))
                }
                _ => Sharing::Exclusive,
            },
            Some(_) if r.is_concurrent() => Sharing::Concurrent(None),
            Some(_) => Sharing::Exclusive,
        })
        .collect();
    let mut state: Vec<Vec<Sub>> = graph
        .resources
        .iter()
        .enumerate()
        .map(|(ri, r)| {
            let a = r.initial_access();
            let info = a.info();
            let lane = r
                .initial_family()
                .and_then(|f| plan.lanes.iter().position(|l| l.family == f))
                .unwrap_or(0);
            let ev = Event {
                submission: None,
                lane,
                stage: info.stage,
                access: info.access,
                chain: S::NONE,
                visible: A::NONE,
            };
            let is_image = matches!(r.kind, ResourceKind::Image(_));
            let s = Sub {
                layout: if is_image {
                    info.layout
                } else {
                    vk::ImageLayout::UNDEFINED
                },
                write: (a != Access::Nothing && info.writes).then_some(ev),
                reads: if a != Access::Nothing && !info.writes {
                    vec![ev]
                } else {
                    Vec::new()
                },
                released: None,
                defined: a != Access::Nothing,
                owner: r
                    .initial_family()
                    .filter(|_| a != Access::Nothing && sharing[ri] == Sharing::Exclusive),
            };
            vec![s; r.subresource_count()]
        })
        .collect();

    // reach[s]: submissions complete before s's commands start, each with
    // the stages of s (and of later commands on its lane) that are ordered
    // after it: a semaphore wait orders only the stages it names, and a
    // barrier whose first scope meets those stages chains them to its
    // second. A signal covers everything earlier on its lane's queue
    // (signalled[s]). Built submission by submission in the loop below,
    // because barriers extend it.
    let mut reach: Vec<BTreeMap<usize, Cover>> = Vec::with_capacity(plan.submissions.len());
    let mut signalled: Vec<BTreeSet<usize>> = Vec::with_capacity(plan.submissions.len());
    let multi = plan.lanes.len() > 1;
    let ordered = |ev: &Event,
                   si: usize,
                   lane: usize,
                   stage: S,
                   needs: A,
                   reach: &BTreeMap<usize, Cover>|
     -> bool {
        let covered = |c: &Cover| {
            if needs.is_empty() {
                c.ordered.contains(stage)
            } else {
                c.visible.contains(stage)
            }
        };
        match ev.submission {
            Some(s) if reach.get(&s).is_some_and(covered) => true,
            None if multi && (reach.contains_key(&0) || si == 0) && ev.lane != lane => true,
            _ => ev.lane == lane && ev.chain.contains(stage) && ev.visible.contains(needs),
        }
    };
    let graphics_family = plan.lanes.first().map(|l| l.family);

    let mut memory = memory::SharedMemory::new(graph, plan, &mut problems);
    let mut seen_pass = vec![false; graph.passes.len()];
    for (si, sub) in plan.submissions.iter().enumerate() {
        let lane = sub.lane;
        let family = plan.lanes.get(lane).map(|l| l.family).unwrap_or(0);
        // A lane on another family than graphics is vkao's compute-only
        // family: graphics stages in its barriers or waits are invalid there.
        let supported = if Some(family) == graphics_family {
            ALL_STAGES
        } else {
            COMPUTE_QUEUE_STAGES
        };
        let prev = (0..si).rev().find(|&p| plan.submissions[p].lane == lane);
        let mut cover = prev.map(|p| reach[p].clone()).unwrap_or_default();
        for w in &sub.waits {
            if !supported.contains(w.stage) {
                problems.push(Finding::new(FindingKind::UnsupportedStage, format!(
                    "submission {si} waits at {:?}, which family {family} (compute only) does not support",
                    w.stage
                )));
            }
            if w.submission >= si {
                problems.push(Finding::new(
                    FindingKind::Structure,
                    format!(
                        "submission {si} waits for later submission {}",
                        w.submission
                    ),
                ));
                continue;
            }
            for &t in &signalled[w.submission] {
                let c = cover.entry(t).or_default();
                c.ordered |= second_scope(w.stage);
                c.visible |= second_scope(w.stage);
            }
        }
        let mut cx = BarrierCtx {
            si,
            lane,
            family,
            multi,
            supported,
            reach: cover,
            sharing: &sharing,
        };
        for &pi in &sub.passes {
            let Some(pp) = plan.passes.get(pi) else {
                problems.push(Finding::new(
                    FindingKind::Structure,
                    format!("submission {si} names missing pass {pi}"),
                ));
                continue;
            };
            if pp.lane != lane {
                problems.push(Finding::new(
                    FindingKind::Structure,
                    format!(
                        "pass '{}' is on lane {} but submitted on lane {lane}",
                        pp.name, pp.lane
                    ),
                ));
            }
            for b in &pp.barriers {
                memory.before_barrier(graph, &mut state, b, &cx, &mut problems);
                cx.barrier(graph, &mut state, b, &mut problems);
                memory.after_barrier(b, lane);
            }
            let Some(decl) = graph.passes.get(pp.decl) else {
                problems.push(Finding::new(
                    FindingKind::Structure,
                    format!("pass '{}' has no declaration", pp.name),
                ));
                continue;
            };
            seen_pass[pp.decl] = true;
            // A pass's accesses happen together: check every one against the
            // state before the pass, then apply their combined effect.
            let mut effects: BTreeMap<(usize, usize), (S, A, bool, bool)> = BTreeMap::new();
            for a in &decl.accesses {
                let ri = a.resource as usize;
                let r = &graph.resources[ri];
                let layers = r.image_desc().map(|d| d.array_layers).unwrap_or(1);
                let (m0, m1, l0, l1) = r
                    .image_desc()
                    .and_then(|d| a.range.resolve(d))
                    .unwrap_or((0, 1, 0, 1));
                let info = a.access.info();
                for m in m0..m1 {
                    for l in l0..l1 {
                        let idx = (m * layers + l) as usize;
                        let st = &state[ri][idx];
                        let what = format!(
                            "pass '{}' {:?} of '{}' mip {m} layer {l}",
                            pp.name, a.access, r.name
                        );
                        if r.image_desc().is_some() && st.layout != info.layout {
                            problems.push(Finding::new(
                                FindingKind::Layout,
                                format!(
                                    "{what}: layout is {:?}, needs {:?}",
                                    st.layout, info.layout
                                ),
                            ));
                        }
                        if st.released.is_some() {
                            problems.push(Finding::new(
                                FindingKind::Ownership,
                                format!("{what}: used while released to another family"),
                            ));
                        }
                        match &sharing[ri] {
                            Sharing::Exclusive => {
                                if let Some(o) = st.owner.filter(|&o| o != family) {
                                    problems.push(Finding::new(
                                        FindingKind::Ownership,
                                        format!(
                                        "{what}: used on family {family} while family {o} owns it"
                                    ),
                                    ));
                                }
                            }
                            Sharing::Concurrent(Some(fams)) if !fams.contains(&family) => {
                                problems.push(Finding::new(FindingKind::Ownership, format!(
                                    "{what}: used on family {family}, which the CONCURRENT image does not list ({fams:?})"
                                )));
                            }
                            Sharing::Concurrent(_) => {}
                        }
                        if let Some(w) = &st.write {
                            let needs = if info.reads { info.access } else { A::NONE };
                            if !ordered(w, si, lane, info.stage, needs, &cx.reach) {
                                problems.push(Finding::new(
                                    FindingKind::Hazard,
                                    format!("{what}: not ordered after the write at {:?}", w.stage),
                                ));
                            }
                        }
                        if info.writes {
                            for rd in &st.reads {
                                if !ordered(rd, si, lane, info.stage, A::NONE, &cx.reach) {
                                    problems.push(Finding::new(
                                        FindingKind::Hazard,
                                        format!(
                                            "{what}: write not ordered after a read at {:?}",
                                            rd.stage
                                        ),
                                    ));
                                }
                            }
                        }
                        let e =
                            effects
                                .entry((ri, idx))
                                .or_insert((S::NONE, A::NONE, false, false));
                        e.0 |= info.stage;
                        e.1 |= info.access;
                        e.2 |= info.writes;
                        e.3 |= info.reads;
                    }
                }
            }
            for ((ri, idx), (stage, access, writes, reads)) in effects {
                let st = &mut state[ri][idx];
                if reads && !writes && !st.defined {
                    let m = idx as u32
                        / graph.resources[ri]
                            .image_desc()
                            .map_or(1, |d| d.array_layers);
                    problems.push(Finding::new(
                        FindingKind::Contents,
                        format!(
                            "pass '{}' reads '{}' mip {m}, whose contents nothing wrote",
                            pp.name, graph.resources[ri].name
                        ),
                    ));
                }
                let ev = Event {
                    submission: Some(si),
                    lane,
                    stage,
                    access,
                    chain: S::NONE,
                    visible: A::NONE,
                };
                memory.record_use(ri, ev);
                if writes {
                    st.write = Some(ev);
                    st.reads.clear();
                    st.defined = true;
                } else {
                    st.reads.push(ev);
                }
                if sharing[ri] == Sharing::Exclusive && st.defined {
                    st.owner = Some(family);
                }
            }
        }
        for b in &sub.end_barriers {
            memory.before_barrier(graph, &mut state, b, &cx, &mut problems);
            cx.barrier(graph, &mut state, b, &mut problems);
            memory.after_barrier(b, lane);
        }
        reach.push(cx.reach);
        // The signal (ALL_COMMANDS) follows every command of the lane so
        // far, and so every submission those commands were ordered after.
        let mut done: BTreeSet<usize> = reach[si]
            .iter()
            .filter(|(_, c)| !c.ordered.is_empty())
            .map(|(&t, _)| t)
            .collect();
        done.insert(si);
        if let Some(p) = prev {
            done.extend(signalled[p].iter().copied());
        }
        signalled.push(done);
    }
    for (i, seen) in seen_pass.iter().enumerate() {
        if !seen {
            problems.push(Finding::new(
                FindingKind::Structure,
                format!("pass '{}' is not in the plan", graph.passes[i].name),
            ));
        }
    }
    // A release left pending is the caller's to acquire only for an export
    // to a family other than the graphics family (which vkao acquires).
    let graphics = plan.lanes.first().map(|l| l.family);
    for (ri, r) in graph.resources.iter().enumerate() {
        for st in &state[ri] {
            if let Some((_, dst, ..)) = st.released {
                let callers =
                    r.export.and_then(|e| e.queue_family) == Some(dst) && Some(dst) != graphics;
                if !callers {
                    problems.push(Finding::new(
                        FindingKind::Ownership,
                        format!(
                            "'{}' is released to family {dst} but never acquired",
                            r.name
                        ),
                    ));
                }
            }
        }
        let Some(export) = r.export else {
            continue;
        };
        let want = export.access.info().layout;
        for st in &state[ri] {
            // Where the frame leaves it: in place, or released to a family.
            let (layout, owner) = match st.released {
                Some((_, dst, _, new, _)) => (new, Some(dst)),
                None => (st.layout, st.owner),
            };
            if r.image_desc().is_some() && layout != want {
                problems.push(Finding::new(
                    FindingKind::Layout,
                    format!("'{}' ends in {layout:?}, export asks for {want:?}", r.name),
                ));
            }
            let family = export
                .queue_family
                .filter(|&f| f != vk::QUEUE_FAMILY_IGNORED);
            if let (Some(f), Sharing::Exclusive, true) = (family, &sharing[ri], st.defined) {
                if owner != Some(f) {
                    problems.push(Finding::new(
                        FindingKind::Ownership,
                        format!(
                            "'{}' ends owned by {owner:?}, export asks for family {f}",
                            r.name
                        ),
                    ));
                }
            }
        }
    }
    problems
}

/// A barrier whose first scope meets the stages a wait covers extends the
/// wait to the barrier's second scope.
fn chain_waits(cover: &mut BTreeMap<usize, Cover>, b: &Barrier) {
    let src = first_scope(b.src_stage);
    for c in cover.values_mut() {
        if c.ordered.intersects(src) {
            c.ordered |= second_scope(b.dst_stage);
        }
    }
}

/// What a semaphore wait (and the barriers chained to it) gives the later
/// commands of a lane about an earlier submission.
#[derive(Debug, Clone, Copy, Default)]
struct Cover {
    /// Stages ordered after it.
    ordered: S,
    /// Stages whose accesses see its writes: only those the wait itself
    /// names (the semaphore makes every write visible to them). A chained
    /// barrier orders more stages, but this model does not track which
    /// accesses its own visibility operation reaches, so it counts for
    /// execution only.
    visible: S,
}
