//! The compiled plan: plain data, no device. It says in which order passes
//! run, on which lane, with which barriers, which submissions wait on which,
//! and which transients exist. It prints as text so it can be read in logs.

use crate::base::{ImageDesc, QueueClass, Subresources};
use ash::vk;
use std::fmt;

/// One queue the plan submits to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lane {
    /// What the lane is for.
    pub class: QueueClass,
    /// Queue family of the lane's queue.
    pub family: u32,
    /// Whether the lane shares its `VkQueue` with lane 0.
    pub same_queue_as_graphics: bool,
}

/// What a barrier applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BarrierTarget {
    /// A range of an image's subresources.
    Image {
        /// The mips and layers, counts resolved (never `u32::MAX`).
        range: Subresources,
        /// Layout before.
        old_layout: vk::ImageLayout,
        /// Layout after.
        new_layout: vk::ImageLayout,
    },
    /// A whole buffer.
    Buffer,
}

/// A sync2 barrier, device-free.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Barrier {
    /// Resource index in the graph.
    pub resource: u32,
    /// Image range and layouts, or buffer.
    pub target: BarrierTarget,
    /// Stages that must finish first.
    pub src_stage: vk::PipelineStageFlags2,
    /// Writes made available.
    pub src_access: vk::AccessFlags2,
    /// Stages that wait.
    pub dst_stage: vk::PipelineStageFlags2,
    /// Accesses the memory is made visible to.
    pub dst_access: vk::AccessFlags2,
    /// Releasing family (`QUEUE_FAMILY_IGNORED` when no transfer).
    pub src_family: u32,
    /// Acquiring family (`QUEUE_FAMILY_IGNORED` when no transfer).
    pub dst_family: u32,
}

impl Barrier {
    /// Whether this barrier transfers queue-family ownership.
    pub fn is_ownership_transfer(&self) -> bool {
        self.src_family != self.dst_family
    }
    /// Whether it changes an image layout.
    pub fn is_layout_transition(&self) -> bool {
        matches!(self.target, BarrierTarget::Image { old_layout, new_layout, .. } if old_layout != new_layout)
    }
}

/// A pass in execution order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlannedPass {
    /// Index of the pass in the graph's declaration order.
    pub decl: usize,
    /// Its name (debug label, timestamp row).
    pub name: String,
    /// Lane it runs on.
    pub lane: usize,
    /// Barriers recorded just before it, in one `vkCmdPipelineBarrier2`.
    pub barriers: Vec<Barrier>,
}

/// A semaphore wait of one submission on an earlier one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wait {
    /// The earlier submission (index into `Plan::submissions`).
    pub submission: usize,
    /// Stages of this submission that wait.
    pub stage: vk::PipelineStageFlags2,
}

/// One `vkQueueSubmit2` batch.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Submission {
    /// Lane it is submitted to.
    pub lane: usize,
    /// Earlier submissions it waits for (on other lanes).
    pub waits: Vec<Wait>,
    /// Passes it records, as indices into `Plan::passes`.
    pub passes: Vec<usize>,
    /// Barriers after its last pass: ownership releases and final transitions.
    pub end_barriers: Vec<Barrier>,
}

/// A graph-owned resource the executor must provide.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Transient {
    /// An image.
    Image {
        /// Resource index.
        resource: u32,
        /// Name.
        name: String,
        /// Shape.
        desc: ImageDesc,
        /// Usage derived from every declared access.
        usage: vk::ImageUsageFlags,
        /// Families for CONCURRENT sharing; empty means EXCLUSIVE.
        concurrent_families: Vec<u32>,
    },
    /// A buffer.
    Buffer {
        /// Resource index.
        resource: u32,
        /// Name.
        name: String,
        /// Size in bytes.
        size: u64,
        /// Usage derived from every declared access.
        usage: vk::BufferUsageFlags,
        /// Families for CONCURRENT sharing; empty means EXCLUSIVE.
        concurrent_families: Vec<u32>,
    },
}

impl Transient {
    /// Resource index.
    pub fn resource(&self) -> u32 {
        match self {
            Transient::Image { resource, .. } | Transient::Buffer { resource, .. } => *resource,
        }
    }
}

/// Transient images that take turns in one stretch of device memory: each
/// holds it from its first pass to its last, the next one starts after,
/// and the stretch is as large as its largest occupant.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemoryRegion {
    /// The transients that hold it, in the order they do.
    pub occupants: Vec<Occupant>,
    /// The largest occupant's texel bytes (the device adds its alignment).
    pub texel_bytes: u64,
}

/// One transient's turn in a [`MemoryRegion`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Occupant {
    /// Resource index.
    pub resource: u32,
    /// The first plan pass (index into `Plan::passes`) that touches it.
    pub first_pass: usize,
    /// The last plan pass that touches it.
    pub last_pass: usize,
}

/// The result of `FrameGraph::compile`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    /// Lanes (lane 0 is always graphics).
    pub lanes: Vec<Lane>,
    /// Passes in execution order.
    pub passes: Vec<PlannedPass>,
    /// Submissions in submit order.
    pub submissions: Vec<Submission>,
    /// Graph-owned resources.
    pub transients: Vec<Transient>,
    /// Where the transient images live: every one is an occupant of exactly
    /// one region, and those whose lifetimes do not overlap share one.
    pub memory: Vec<MemoryRegion>,
    /// Resource names, indexed like the graph (for printing).
    pub resource_names: Vec<String>,
    pub(crate) graph_id: u64,
}

impl Plan {
    /// Every barrier in the plan, wherever it is recorded.
    pub fn all_barriers(&self) -> impl Iterator<Item = &Barrier> {
        self.passes
            .iter()
            .flat_map(|p| p.barriers.iter())
            .chain(self.submissions.iter().flat_map(|s| s.end_barriers.iter()))
    }

    /// The planned pass with this name, if any.
    pub fn pass(&self, name: &str) -> Option<&PlannedPass> {
        self.passes.iter().find(|p| p.name == name)
    }

    /// The memory region transient `resource` lies in, if it is an image
    /// the plan creates.
    pub fn region_of(&self, resource: u32) -> Option<usize> {
        self.memory
            .iter()
            .position(|r| r.occupants.iter().any(|o| o.resource == resource))
    }

    /// Texel bytes of every region together: what the transient images
    /// cost, before the device's alignment.
    pub fn placed_texel_bytes(&self) -> u64 {
        self.memory.iter().map(|r| r.texel_bytes).sum()
    }

    /// Index of the submission that records plan pass `pass`.
    pub fn submission_of(&self, pass: usize) -> Option<usize> {
        self.submissions
            .iter()
            .position(|s| s.passes.contains(&pass))
    }
}

fn stage_names(s: vk::PipelineStageFlags2) -> String {
    if s == vk::PipelineStageFlags2::NONE {
        "NONE".into()
    } else {
        format!("{s:?}")
    }
}

fn access_names(a: vk::AccessFlags2) -> String {
    if a == vk::AccessFlags2::NONE {
        "NONE".into()
    } else {
        format!("{a:?}")
    }
}

impl Barrier {
    fn write_line(&self, f: &mut fmt::Formatter<'_>, names: &[String]) -> fmt::Result {
        let name = names
            .get(self.resource as usize)
            .map(String::as_str)
            .unwrap_or("?");
        match self.target {
            BarrierTarget::Image {
                range: r,
                old_layout,
                new_layout,
            } => write!(
                f,
                "      image '{name}' mips {}+{} layers {}+{}: {old_layout:?} -> {new_layout:?}",
                r.base_mip, r.mip_count, r.base_layer, r.layer_count
            )?,
            BarrierTarget::Buffer => write!(f, "      buffer '{name}'")?,
        }
        write!(
            f,
            "; {} / {} -> {} / {}",
            stage_names(self.src_stage),
            access_names(self.src_access),
            stage_names(self.dst_stage),
            access_names(self.dst_access)
        )?;
        if self.is_ownership_transfer() {
            write!(f, "; family {} -> {}", self.src_family, self.dst_family)?;
        }
        writeln!(f)
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "plan: {} lane(s), {} pass(es), {} submission(s)",
            self.lanes.len(),
            self.passes.len(),
            self.submissions.len()
        )?;
        for (i, l) in self.lanes.iter().enumerate() {
            writeln!(
                f,
                "  lane {i}: {:?}, family {}{}",
                l.class,
                l.family,
                if l.same_queue_as_graphics && i > 0 {
                    ", same queue as lane 0"
                } else {
                    ""
                }
            )?;
        }
        for t in &self.transients {
            match t {
                Transient::Image {
                    name,
                    desc,
                    usage,
                    concurrent_families,
                    ..
                } => writeln!(
                    f,
                    "  transient image '{name}' {}x{}x{} {:?} mips {} layers {} usage {usage:?} {}",
                    desc.extent.width,
                    desc.extent.height,
                    desc.extent.depth,
                    desc.format,
                    desc.mip_levels,
                    desc.array_layers,
                    if concurrent_families.is_empty() {
                        "EXCLUSIVE".to_owned()
                    } else {
                        format!("CONCURRENT {concurrent_families:?}")
                    }
                )?,
                Transient::Buffer {
                    name,
                    size,
                    usage,
                    concurrent_families,
                    ..
                } => writeln!(
                    f,
                    "  transient buffer '{name}' {size} bytes usage {usage:?} {}",
                    if concurrent_families.is_empty() {
                        "EXCLUSIVE".to_owned()
                    } else {
                        format!("CONCURRENT {concurrent_families:?}")
                    }
                )?,
            }
        }
        for (ri, region) in self.memory.iter().enumerate() {
            let turns: Vec<String> = region
                .occupants
                .iter()
                .map(|o| {
                    let name = self
                        .resource_names
                        .get(o.resource as usize)
                        .map(String::as_str)
                        .unwrap_or("?");
                    format!("'{name}' passes {}-{}", o.first_pass, o.last_pass)
                })
                .collect();
            writeln!(
                f,
                "  memory region {ri}, {} texel bytes: {}",
                region.texel_bytes,
                turns.join(", then ")
            )?;
        }
        for (si, s) in self.submissions.iter().enumerate() {
            write!(f, "  submission {si} on lane {}", s.lane)?;
            if !s.waits.is_empty() {
                let w: Vec<String> = s
                    .waits
                    .iter()
                    .map(|w| format!("#{}", w.submission))
                    .collect();
                write!(f, ", waits for {}", w.join(", "))?;
            }
            writeln!(f)?;
            for &pi in &s.passes {
                let p = &self.passes[pi];
                writeln!(
                    f,
                    "    pass '{}'{}",
                    p.name,
                    if p.barriers.is_empty() {
                        String::new()
                    } else {
                        format!(" after {} barrier(s):", p.barriers.len())
                    }
                )?;
                for b in &p.barriers {
                    b.write_line(f, &self.resource_names)?;
                }
            }
            if !s.end_barriers.is_empty() {
                writeln!(f, "    end: {} barrier(s):", s.end_barriers.len())?;
                for b in &s.end_barriers {
                    b.write_line(f, &self.resource_names)?;
                }
            }
        }
        Ok(())
    }
}
