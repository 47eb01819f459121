//! Placing transient images by lifetime: images whose passes do not
//! overlap take turns in one memory region, the way Frostbite's and
//! Granite's frame graphs alias their transients.
//!
//! A turn is handed over only where the model can prove it safe with an
//! execution dependency alone:
//! - both images live on one lane, so the queue's submission order and
//!   one barrier order them (across lanes, a semaphore would have to);
//! - the earlier image's last access of every subresource it wrote is a
//!   read, so each of its writes was already made available by the barrier
//!   before that read, and nothing of it is left in a cache to land later;
//! - the later image starts from UNDEFINED (every transient does), and each
//!   of its first barriers waits for the stages of the earlier one's uses.
//!
//! Buffers and CONCURRENT images keep memory of their own.

use super::*;
use crate::graph::plan::{MemoryRegion, Occupant};

/// What placement needs to know of one transient image.
struct Lifetime {
    resource: u32,
    first: usize,
    last: usize,
    /// The one lane every use is on, or `None` when it crosses lanes.
    lane: Option<usize>,
    /// Stages of every use, which the next occupant's barriers wait for.
    stages: vk::PipelineStageFlags2,
    /// Whether every subresource it wrote was read after its last write.
    hands_over: bool,
    bytes: u64,
}

impl Compiler<'_, '_> {
    fn lifetimes(&self, passes: &[PlannedPass], transients: &[Transient]) -> Vec<Lifetime> {
        let mut out = Vec::new();
        for t in transients {
            let Transient::Image {
                resource,
                desc,
                concurrent_families,
                ..
            } = t
            else {
                continue;
            };
            let r = &self.graph.resources[*resource as usize];
            let layers = desc.array_layers;
            // Per subresource: whether its last access wrote it.
            let mut last_wrote = vec![false; r.subresource_count()];
            let mut life = Lifetime {
                resource: *resource,
                first: usize::MAX,
                last: 0,
                lane: None,
                stages: vk::PipelineStageFlags2::NONE,
                hands_over: true,
                bytes: desc.texel_bytes().unwrap_or(0),
            };
            let mut lanes = BTreeSet::new();
            for (pi, p) in passes.iter().enumerate() {
                let mut touched = false;
                let mut wrote = vec![false; last_wrote.len()];
                let mut read = vec![false; last_wrote.len()];
                for a in self.graph.passes[p.decl]
                    .accesses
                    .iter()
                    .filter(|a| a.resource == *resource)
                {
                    touched = true;
                    let info = a.access.info();
                    life.stages |= info.stage;
                    let (m0, m1, l0, l1) = a.range.resolve(desc).unwrap_or((0, 1, 0, 1));
                    for m in m0..m1 {
                        for l in l0..l1 {
                            let idx = (m * layers + l) as usize;
                            wrote[idx] |= info.writes;
                            read[idx] |= info.reads;
                        }
                    }
                }
                if touched {
                    life.first = life.first.min(pi);
                    life.last = pi;
                    lanes.insert(p.lane);
                    // A pass that reads and writes a subresource leaves it written.
                    for idx in 0..last_wrote.len() {
                        if wrote[idx] {
                            last_wrote[idx] = true;
                        } else if read[idx] {
                            last_wrote[idx] = false;
                        }
                    }
                }
            }
            if life.first == usize::MAX {
                continue;
            }
            life.hands_over = !last_wrote.iter().any(|&w| w);
            life.lane = match (lanes.len(), concurrent_families.is_empty()) {
                (1, true) => lanes.first().copied(),
                _ => None,
            };
            out.push(life);
        }
        out.sort_by_key(|l| (l.first, l.resource));
        out
    }

    /// Gives every transient image a memory region, shares regions between
    /// images whose lifetimes do not overlap, and makes each new occupant's
    /// first barriers wait for the uses of the one before it.
    pub(super) fn place_memory(
        &self,
        passes: &mut [PlannedPass],
        transients: &[Transient],
    ) -> Vec<MemoryRegion> {
        let mut regions: Vec<MemoryRegion> = Vec::new();
        // Each region's latest occupant, whose uses the next one waits for.
        let mut tenants: Vec<Lifetime> = Vec::new();
        let mut waits: Vec<(u32, vk::PipelineStageFlags2)> = Vec::new();
        for life in self.lifetimes(passes, transients) {
            // The region whose size grows least, then the smallest one.
            let chosen = (0..regions.len())
                .filter(|&i| {
                    let t = &tenants[i];
                    life.lane.is_some()
                        && t.lane == life.lane
                        && t.hands_over
                        && t.last < life.first
                })
                .min_by_key(|&i| {
                    let size = regions[i].texel_bytes;
                    (life.bytes.saturating_sub(size), size)
                });
            let occupant = Occupant {
                resource: life.resource,
                first_pass: life.first,
                last_pass: life.last,
            };
            match chosen {
                Some(i) => {
                    waits.push((life.resource, tenants[i].stages));
                    let region = &mut regions[i];
                    region.occupants.push(occupant);
                    region.texel_bytes = region.texel_bytes.max(life.bytes);
                    tenants[i] = life;
                }
                None => {
                    regions.push(MemoryRegion {
                        occupants: vec![occupant],
                        texel_bytes: life.bytes,
                    });
                    tenants.push(life);
                }
            }
        }
        for (resource, stages) in waits {
            for b in passes.iter_mut().flat_map(|p| p.barriers.iter_mut()) {
                let starts = matches!(
                    b.target,
                    BarrierTarget::Image { old_layout, new_layout, .. }
                        if old_layout == vk::ImageLayout::UNDEFINED && new_layout != old_layout
                );
                if b.resource == resource && starts {
                    b.src_stage |= stages;
                }
            }
        }
        regions
    }
}
