//! Blur nodes over the packed AO texel, shared by every technique: URP's
//! three (bilateral, 7×7 Gaussian, Kawase) and none. Each ends in a pass
//! that writes visibility (1 − occlusion) into the caller's output image.

use crate::error::{Error, Result};
use crate::exec::{PipelineSet, SpecConstants};
use crate::graph::{FrameGraph, ImageDesc, ImageHandle, QueueClass};
use crate::shader::interface as iface;
use crate::shader::interface::OutputFormat;
use crate::shader::Module;
use ash::vk;

/// Which blur follows the AO pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Blur {
    /// No filtering: the raw AO is resolved to visibility.
    None,
    /// URP high: separable bilateral (normal-weighted) then a small
    /// normal-weighted 5-tap pass.
    #[default]
    Bilateral,
    /// URP medium: separable 7×7 Gaussian with bilinear taps.
    Gaussian,
    /// URP low: one Kawase pass (four diagonal bilinear taps).
    Kawase,
}

impl std::str::FromStr for Blur {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        crate::ao::parse_named(s, &Blur::ALL, Blur::name, "blur")
    }
}

impl Blur {
    /// Every blur, for loops in tests and tools.
    pub const ALL: [Blur; 4] = [Blur::None, Blur::Bilateral, Blur::Gaussian, Blur::Kawase];

    /// The lower-case name used on command lines.
    pub fn name(self) -> &'static str {
        match self {
            Blur::None => "none",
            Blur::Bilateral => "bilateral",
            Blur::Gaussian => "gaussian",
            Blur::Kawase => "kawase",
        }
    }
}

/// Where a blur's passes go: the graph, the pipelines, the lane and the
/// size of every pass.
struct Passes<'a, 'g> {
    graph: &'a mut FrameGraph<'g>,
    pipelines: &'a PipelineSet,
    queue: QueueClass,
    size: (u32, u32),
}

impl Passes<'_, '_> {
    /// One pass of blur.comp's `kind` along `axis`, reading `src`
    /// (bilinear) and writing `dst`.
    fn add(
        &mut self,
        name: &str,
        module: Module,
        (kind, axis): (i32, i32),
        src: ImageHandle,
        dst: ImageHandle,
    ) -> Result<ImageHandle> {
        // Every output variant of blur.comp has blur_packed's ids and slots.
        let pipe = self.pipelines.get(
            module,
            &SpecConstants::new()
                .i32(iface::blur::spec::KIND, kind)
                .i32(iface::blur::spec::AXIS, axis)
                .i32(iface::blur::spec::ITERATION, 0),
        )?;
        let mut p = self.graph.add_pass(name, self.queue);
        p.sampled_linear(iface::blur::binding::SRC, src);
        let dst = p.storage(iface::blur::binding::DST, dst);
        p.dispatch(&pipe, &[], pipe.groups_for(self.size.0, self.size.1, 1));
        Ok(dst)
    }

    /// An intermediate image of the blur's size.
    fn temp(&mut self, name: &str, format: vk::Format) -> ImageHandle {
        let (w, h) = self.size;
        self.graph
            .create_image(name, ImageDesc::new_2d(w, h, format))
    }
}

/// Adds the passes of `blur` from the packed AO image `raw` (RGBA8, a
/// transient the caller no longer needs) to `output`, whose format picks the
/// final module (see `inputs::output_module`). Returns `output`'s new version.
/// The vertical pass of the bilateral blur writes back into `raw`, so every
/// blur needs at most two RGBA8 transients.
pub(crate) fn add_blur(
    graph: &mut FrameGraph<'_>,
    pipelines: &PipelineSet,
    blur: Blur,
    raw: ImageHandle,
    output: ImageHandle,
    output_format: OutputFormat,
    queue: QueueClass,
) -> Result<ImageHandle> {
    let d = graph.input_desc(raw, "AO image")?;
    let output_module = crate::ao::output_variant(Module::BlurPacked, output_format)?;
    let mut passes = Passes {
        graph,
        pipelines,
        queue,
        size: (d.extent.width, d.extent.height),
    };
    match blur {
        Blur::None => passes.add("ao resolve", output_module, (0, 0), raw, output),
        Blur::Kawase => passes.add("blur kawase", output_module, (4, 0), raw, output),
        Blur::Gaussian => {
            // The second axis reads only occlusion, so the first writes
            // R8: 5 bytes per pixel instead of 8 (which row padding pushed
            // over the budget at sizes such as 1366x768).
            let t = passes.temp("blur gaussian x", vk::Format::R8_UNORM);
            let t = passes.add("blur gaussian x", Module::BlurOcclusion, (3, 0), raw, t)?;
            passes.add("blur gaussian y", output_module, (3, 1), t, output)
        }
        Blur::Bilateral => {
            let t = passes.temp("blur bilateral x", vk::Format::R8G8B8A8_UNORM);
            let t = passes.add("blur bilateral x", Module::BlurPacked, (1, 0), raw, t)?;
            let raw = passes.add("blur bilateral y", Module::BlurPacked, (1, 1), t, raw)?;
            passes.add("blur bilateral final", output_module, (2, 0), raw, output)
        }
    }
}
