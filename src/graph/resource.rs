//! The typed, versioned handles passes use, and what a graph records about
//! each resource.
//!
//! A handle names a resource *and* the version a pass saw. Every write returns
//! a newer handle, so using an old one after a later write is caught by
//! `compile` instead of silently reading the wrong contents.

use crate::base::{Access, BufferDesc, ExportState, ImageDesc, ImportedBuffer, ImportedImage};
use ash::vk;

/// Defines a handle type: the two kinds differ only in what they name, and
/// keeping them separate types stops a buffer being bound as an image.
macro_rules! handle {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub struct $name {
            pub(crate) graph: u64,
            pub(crate) index: u32,
            pub(crate) version: u32,
        }

        impl $name {
            /// The first version of resource `index` of graph `graph`.
            pub(crate) fn first(graph: u64, index: u32) -> Self {
                Self {
                    graph,
                    index,
                    version: 0,
                }
            }
            /// Index of the resource in its graph (stable across versions).
            pub fn index(self) -> u32 {
                self.index
            }
            /// Version this handle refers to.
            pub fn version(self) -> u32 {
                self.version
            }
        }
    };
}

handle!(
    /// A versioned reference to an image of one frame graph.
    ImageHandle
);
handle!(
    /// A versioned reference to a buffer of one frame graph.
    BufferHandle
);

/// What kind of resource an index names.
#[derive(Debug, Clone)]
pub(crate) enum ResourceKind {
    Image(ImageDesc),
    Buffer(BufferDesc),
}

/// Where a resource comes from.
#[derive(Debug, Clone)]
pub(crate) enum Origin {
    Transient,
    ImportedImage(ImportedImage),
    ImportedBuffer(ImportedBuffer),
}

/// One resource declared in a graph.
#[derive(Debug, Clone)]
pub(crate) struct ResourceDecl {
    pub name: String,
    pub kind: ResourceKind,
    pub origin: Origin,
    /// Newest version handed out.
    pub version: u32,
    pub export: Option<ExportState>,
    /// Shared CONCURRENTLY between families instead of ownership transfers.
    pub concurrent: bool,
}

impl ResourceDecl {
    pub fn image_desc(&self) -> Option<&ImageDesc> {
        match &self.kind {
            ResourceKind::Image(d) => Some(d),
            ResourceKind::Buffer(_) => None,
        }
    }
    pub fn subresource_count(&self) -> usize {
        match &self.kind {
            ResourceKind::Image(d) => d.subresource_count(),
            ResourceKind::Buffer(_) => 1,
        }
    }
    pub fn is_imported(&self) -> bool {
        !matches!(self.origin, Origin::Transient)
    }
    /// The access the resource is in at frame start.
    pub fn initial_access(&self) -> Access {
        match &self.origin {
            Origin::Transient => Access::Nothing,
            Origin::ImportedImage(i) => i.current,
            Origin::ImportedBuffer(b) => b.current,
        }
    }
    /// Whether queue-family ownership does not apply: a transient marked
    /// `share_concurrently`, or an import whose family is
    /// `QUEUE_FAMILY_IGNORED` (created CONCURRENT by the caller).
    pub fn is_concurrent(&self) -> bool {
        self.concurrent || self.initial_family() == Some(vk::QUEUE_FAMILY_IGNORED)
    }
    pub fn initial_family(&self) -> Option<u32> {
        match &self.origin {
            Origin::Transient => None,
            Origin::ImportedImage(i) => Some(i.queue_family),
            Origin::ImportedBuffer(b) => Some(b.queue_family),
        }
    }
}
