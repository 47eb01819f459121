//! Importing vkao's own images into a graph: the graph borrows or shares
//! them so their memory outlives the frames that use them. Here, not in the
//! graph, because the graph knows no device objects.

use crate::base::Access;
use crate::gpu::Image;
use crate::graph::{FrameGraph, ImageHandle};

impl<'a> FrameGraph<'a> {
    /// A vkao [`Image`], borrowed for as long as the
    /// graph lives, so it cannot be dropped before the frame is recorded;
    /// the frame then holds a share of its memory until the GPU is done with
    /// it, so dropping it after `execute` is safe too. (`import_image` takes
    /// a raw handle instead, which the caller keeps alive.)
    ///
    /// ```compile_fail
    /// # fn f(gpu: &vkao::Gpu) -> vkao::Result<()> {
    /// use vkao::exec::*;
    /// use vkao::graph::*;
    /// let img = vkao::gpu::Image::new(gpu, "ao", ImageDesc::new_2d(8, 8, ash::vk::Format::R8_UNORM),
    ///     ash::vk::ImageUsageFlags::STORAGE)?;
    /// let mut g = FrameGraph::new();
    /// let h = g.import("ao", &img, Access::Nothing);
    /// drop(img); // error: `img` is still borrowed by the graph
    /// let mut ex = GraphExecutor::new(gpu, LaneMode::Auto)?;
    /// ex.execute(g)?;
    /// # Ok(()) }
    /// ```
    pub fn import(&mut self, name: &str, image: &'a Image, current: Access) -> ImageHandle {
        self.keep_alive.push(image.keep_alive());
        self.import_image(name, image.import(current))
    }

    /// A vkao image the graph does not borrow (the nodes' own noise and
    /// history images, which outlive any one graph): the frame still holds
    /// a share of its memory, so dropping the node mid-frame frees nothing
    /// the GPU uses.
    pub(crate) fn import_shared(
        &mut self,
        name: &str,
        image: &Image,
        current: Access,
    ) -> ImageHandle {
        self.keep_alive.push(image.keep_alive());
        self.import_image(name, image.import(current))
    }
}
