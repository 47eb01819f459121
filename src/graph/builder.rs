//! Declaring a frame: resources, passes and their accesses.
//!
//! Declaration never fails on the spot; misuse is remembered and `compile`
//! reports the first problem, so builder code stays linear and nothing panics.

use super::record::PassContext;
use super::resource::{Origin, ResourceDecl, ResourceKind};
use super::{BufferHandle, ImageHandle};
use crate::base::{
    Access, BufferDesc, ExportState, ImageDesc, ImportedBuffer, ImportedImage, QueueClass,
    Subresources,
};
use crate::error::GraphError;
use std::sync::atomic::{AtomicU64, Ordering};

static NEXT_GRAPH_ID: AtomicU64 = AtomicU64::new(1);

/// Records a pass's commands when the frame executes.
pub(crate) type RecordFn<'a> =
    Box<dyn FnOnce(&mut PassContext<'_>) -> crate::error::Result<()> + 'a>;

/// Index of a pass in its graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PassId(pub(crate) usize);

/// One access a pass declared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct AccessDecl {
    pub resource: u32,
    pub version: u32,
    pub access: Access,
    pub range: Subresources,
}

pub(crate) struct PassDecl<'a> {
    pub name: String,
    pub queue: QueueClass,
    pub accesses: Vec<AccessDecl>,
    pub after: Vec<PassId>,
    pub record: Option<RecordFn<'a>>,
    /// Resources bound to the pass's dispatch, declared with their access.
    pub bindings: Vec<super::Binding>,
    /// The module [`PassBuilder::dispatch`] runs, checked against the
    /// bindings by `compile`.
    pub dispatch: Option<super::bind::DeclaredDispatch>,
}

/// The declarations of one frame. Build it, then hand it to
/// [`GraphExecutor::execute`](crate::exec::GraphExecutor::execute) or
/// [`FrameGraph::compile`] it to look at the plan.
pub struct FrameGraph<'a> {
    pub(crate) id: u64,
    pub(crate) resources: Vec<ResourceDecl>,
    pub(crate) passes: Vec<PassDecl<'a>>,
    pub(crate) errors: Vec<GraphError>,
    /// Shares of imported vkao images, handed to the frame that runs the graph.
    pub(crate) keep_alive: Vec<std::sync::Arc<dyn std::any::Any + Send + Sync>>,
}

impl Default for FrameGraph<'_> {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for FrameGraph<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameGraph")
            .field("id", &self.id)
            .field("resources", &self.resources.len())
            .field("passes", &self.passes.len())
            .finish()
    }
}

impl<'a> FrameGraph<'a> {
    /// An empty graph with a unique identity (handles remember it).
    pub fn new() -> Self {
        Self {
            id: NEXT_GRAPH_ID.fetch_add(1, Ordering::Relaxed),
            resources: Vec::new(),
            passes: Vec::new(),
            errors: Vec::new(),
            keep_alive: Vec::new(),
        }
    }

    fn push_resource(&mut self, name: &str, kind: ResourceKind, origin: Origin) -> u32 {
        if let ResourceKind::Image(d) = &kind {
            let e = d.extent;
            if e.width == 0
                || e.height == 0
                || e.depth == 0
                || d.mip_levels == 0
                || d.array_layers == 0
            {
                self.errors.push(GraphError::ZeroExtent {
                    resource: name.to_owned(),
                    width: e.width,
                    height: e.height,
                    depth: e.depth.min(d.mip_levels).min(d.array_layers),
                });
            } else if let Some(problem) = d.impossibility() {
                // Refused here, not in compile: the compiler keeps state per
                // subresource, and a garbage mip x layer count would make it
                // allocate without bound.
                self.errors.push(GraphError::ImpossibleImage {
                    resource: name.to_owned(),
                    problem: Box::new(problem),
                });
            }
        }
        if let ResourceKind::Buffer(b) = &kind {
            if b.size == 0 {
                self.errors.push(GraphError::ZeroExtent {
                    resource: name.to_owned(),
                    width: 0,
                    height: 1,
                    depth: 1,
                });
            }
        }
        self.resources.push(ResourceDecl {
            name: name.to_owned(),
            kind,
            origin,
            version: 0,
            export: None,
            concurrent: false,
        });
        (self.resources.len() - 1) as u32
    }

    /// A graph-owned image; its memory comes from the executor's pool.
    pub fn create_image(&mut self, name: &str, desc: ImageDesc) -> ImageHandle {
        let index = self.push_resource(name, ResourceKind::Image(desc), Origin::Transient);
        ImageHandle::first(self.id, index)
    }

    /// A graph-owned buffer.
    pub fn create_buffer(&mut self, name: &str, desc: BufferDesc) -> BufferHandle {
        let index = self.push_resource(name, ResourceKind::Buffer(desc), Origin::Transient);
        BufferHandle::first(self.id, index)
    }

    /// An image the caller owns, in the state `image.current` describes.
    pub fn import_image(&mut self, name: &str, image: ImportedImage) -> ImageHandle {
        let kind = ResourceKind::Image(image.desc);
        let index = self.push_resource(name, kind, Origin::ImportedImage(image));
        ImageHandle::first(self.id, index)
    }

    /// A buffer the caller owns.
    pub fn import_buffer(&mut self, name: &str, buffer: ImportedBuffer) -> BufferHandle {
        let kind = ResourceKind::Buffer(buffer.desc);
        let index = self.push_resource(name, kind, Origin::ImportedBuffer(buffer));
        BufferHandle::first(self.id, index)
    }

    fn own_index(&mut self, graph: u64, index: u32, pass: &str) -> Option<usize> {
        if graph != self.id {
            self.errors.push(GraphError::ForeignHandle {
                pass: pass.to_owned(),
                index,
            });
            return None;
        }
        if index as usize >= self.resources.len() {
            self.errors.push(GraphError::UnknownHandle {
                pass: pass.to_owned(),
                index,
            });
            return None;
        }
        Some(index as usize)
    }

    /// Leaves an imported image in `state` after the frame (and hands it to
    /// that queue family). Images that are not exported stay as last used.
    pub fn export_image(&mut self, image: ImageHandle, state: ExportState) {
        if let Some(i) = self.own_index(image.graph, image.index, "export") {
            self.resources[i].export = Some(state);
        }
    }

    /// Leaves an imported buffer in `state` after the frame.
    pub fn export_buffer(&mut self, buffer: BufferHandle, state: ExportState) {
        if let Some(i) = self.own_index(buffer.graph, buffer.index, "export") {
            self.resources[i].export = Some(state);
        }
    }

    /// Shares a transient between queue families with CONCURRENT sharing
    /// instead of ownership transfers (only takes effect when two distinct
    /// families really use it). Worth it for small resources touched often
    /// on both lanes.
    pub fn share_concurrently(&mut self, image: ImageHandle) {
        if let Some(i) = self.own_index(image.graph, image.index, "share_concurrently") {
            self.resources[i].concurrent = true;
        }
    }

    /// Starts declaring a pass that runs on `queue`.
    pub fn add_pass(&mut self, name: &str, queue: QueueClass) -> PassBuilder<'_, 'a> {
        self.passes.push(PassDecl {
            name: name.to_owned(),
            queue,
            accesses: Vec::new(),
            after: Vec::new(),
            record: None,
            bindings: Vec::new(),
            dispatch: None,
        });
        let pass = self.passes.len() - 1;
        PassBuilder { graph: self, pass }
    }

    /// Number of declared passes.
    pub fn pass_count(&self) -> usize {
        self.passes.len()
    }

    /// The shape of an image of this graph (`None` for foreign handles).
    pub fn image_desc(&self, image: ImageHandle) -> Option<ImageDesc> {
        if image.graph != self.id {
            return None;
        }
        self.resources
            .get(image.index as usize)
            .and_then(|r| r.image_desc().copied())
    }

    /// [`Self::image_desc`] for a node's input, named `what` in the error
    /// a foreign handle gets.
    pub(crate) fn input_desc(
        &self,
        image: ImageHandle,
        what: &'static str,
    ) -> crate::error::Result<ImageDesc> {
        self.image_desc(image)
            .ok_or(crate::error::Error::InvalidInput {
                what,
                problem: "not an image of this graph".into(),
            })
    }

    /// Name of a declared resource, for messages.
    pub fn resource_name(&self, index: u32) -> Option<&str> {
        self.resources.get(index as usize).map(|r| r.name.as_str())
    }
}

/// Declares one pass's accesses. Dropping it ends the declaration.
pub struct PassBuilder<'g, 'a> {
    pub(super) graph: &'g mut FrameGraph<'a>,
    pub(super) pass: usize,
}

impl<'a> PassBuilder<'_, 'a> {
    /// The id of this pass, for [`PassBuilder::after`] in later passes.
    pub fn id(&self) -> PassId {
        PassId(self.pass)
    }

    fn declare(
        &mut self,
        graph: u64,
        index: u32,
        version: u32,
        access: Access,
        range: Subresources,
        image: bool,
    ) -> u32 {
        let name = self.graph.passes[self.pass].name.clone();
        let Some(i) = self.graph.own_index(graph, index, &name) else {
            return version;
        };
        let res = &mut self.graph.resources[i];
        let info = access.info();
        let kind_ok = if image {
            info.for_images
        } else {
            info.for_buffers
        };
        if !kind_ok || access == Access::Nothing {
            self.graph.errors.push(GraphError::BadAccess {
                pass: name,
                resource: res.name.clone(),
                access,
                problem: if access == Access::Nothing {
                    "a pass cannot declare Nothing"
                } else if image {
                    "this access is for buffers"
                } else {
                    "this access is for images"
                },
            });
            return version;
        }
        // A pass may touch several ranges of a resource it writes: handles of
        // the version it started from stay valid within the pass, and all its
        // writes produce one new version.
        let written_here = self.graph.passes[self.pass]
            .accesses
            .iter()
            .find(|a| a.resource == index && a.access.writes())
            .map(|a| a.version);
        if written_here == Some(version) {
            self.graph.passes[self.pass].accesses.push(AccessDecl {
                resource: index,
                version,
                access,
                range,
            });
            return if access.writes() {
                res.version
            } else {
                version
            };
        }
        if version != res.version {
            self.graph.errors.push(GraphError::StaleHandle {
                pass: name,
                resource: res.name.clone(),
                used: version,
                current: res.version,
            });
            return version;
        }
        let new_version = if access.writes() {
            res.version += 1;
            res.version
        } else {
            version
        };
        self.graph.passes[self.pass].accesses.push(AccessDecl {
            resource: index,
            version,
            access,
            range,
        });
        new_version
    }

    /// Records that `access` does not fit the call it was passed to.
    fn bad_access(&mut self, resource: u32, access: Access, problem: &'static str) {
        let pass = self.graph.passes[self.pass].name.clone();
        let resource = self.graph.resource_name(resource).unwrap_or("?").to_owned();
        self.graph.errors.push(GraphError::BadAccess {
            pass,
            resource,
            access,
            problem,
        });
    }

    /// Declares a read of every subresource of `image`.
    pub fn read(&mut self, image: ImageHandle, access: Access) -> &mut Self {
        self.read_range(image, access, Subresources::ALL)
    }

    /// Declares a read of some mips / layers of `image`.
    pub fn read_range(
        &mut self,
        image: ImageHandle,
        access: Access,
        range: Subresources,
    ) -> &mut Self {
        if access.writes() {
            self.bad_access(
                image.index,
                access,
                "a write access was passed to read(); use write()",
            );
            return self;
        }
        self.declare(image.graph, image.index, image.version, access, range, true);
        self
    }

    /// Declares a write (or read-write) of every subresource; returns the
    /// handle of the new version.
    #[must_use = "later passes must use the returned version; the old handle names the contents before this write"]
    pub fn write(&mut self, image: ImageHandle, access: Access) -> ImageHandle {
        self.write_range(image, access, Subresources::ALL)
    }

    /// Declares a write of some mips / layers; returns the new version.
    #[must_use = "later passes must use the returned version; the old handle names the contents before this write"]
    pub fn write_range(
        &mut self,
        image: ImageHandle,
        access: Access,
        range: Subresources,
    ) -> ImageHandle {
        if !access.writes() {
            self.bad_access(
                image.index,
                access,
                "a read-only access was passed to write(); use read()",
            );
            return image;
        }
        let version = self.declare(image.graph, image.index, image.version, access, range, true);
        ImageHandle { version, ..image }
    }

    /// A buffer is one subresource.
    fn declare_buffer(&mut self, buffer: BufferHandle, access: Access) -> u32 {
        self.declare(
            buffer.graph,
            buffer.index,
            buffer.version,
            access,
            Subresources::ALL,
            false,
        )
    }

    /// Declares a read of a buffer.
    pub fn read_buffer(&mut self, buffer: BufferHandle, access: Access) -> &mut Self {
        if access.writes() {
            self.bad_access(
                buffer.index,
                access,
                "a write access was passed to read_buffer(); use write_buffer()",
            );
            return self;
        }
        self.declare_buffer(buffer, access);
        self
    }

    /// Declares a write of a buffer; returns the new version.
    #[must_use = "later passes must use the returned version; the old handle names the contents before this write"]
    pub fn write_buffer(&mut self, buffer: BufferHandle, access: Access) -> BufferHandle {
        if !access.writes() {
            self.bad_access(
                buffer.index,
                access,
                "a read-only access was passed to write_buffer(); use read_buffer()",
            );
            return buffer;
        }
        let version = self.declare_buffer(buffer, access);
        BufferHandle { version, ..buffer }
    }

    /// Orders this pass after `other` even without a shared resource.
    pub fn after(&mut self, other: PassId) -> &mut Self {
        self.graph.passes[self.pass].after.push(other);
        self
    }

    /// The commands of the pass, recorded when the frame executes.
    pub fn record(
        &mut self,
        f: impl FnOnce(&mut PassContext<'_>) -> crate::error::Result<()> + 'a,
    ) -> &mut Self {
        let decl = &mut self.graph.passes[self.pass];
        if decl.record.is_some() {
            let pass = decl.name.clone();
            self.graph.errors.push(GraphError::RecordedTwice { pass });
            return self;
        }
        decl.record = Some(Box::new(f));
        self
    }
}
