//! GTAO beyond the spatial presets: the adaptive experiment (slices where
//! the importance map asks) and bent normals.

use super::{main_push, main_spec, pyramid, Gtao, GtaoQuality, GtaoSettings};
use crate::ao::inputs::AoInputs;
use crate::error::{Error, Result};
use crate::graph::{Access, FrameGraph, ImageDesc, ImageHandle};
use crate::shader::interface as iface;
use crate::shader::Module;
use ash::vk;

impl Gtao {
    /// The adaptive preset (an experiment beyond the anchors): a one-slice
    /// base pass, CACAO's importance map over 4×4 blocks of it with its load
    /// counter, then a pass spending 1 to `GtaoSettings::slices_steps` slices
    /// per pixel by importance (steps as in the preset), then the denoiser.
    /// Settings are validated by [`Gtao::add`], the one way in.
    pub(super) fn add_adaptive(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
    ) -> Result<ImageHandle> {
        // Before any pass is added: a refused call leaves the graph as it was.
        if inputs.normals.is_some() {
            return Err(Error::InvalidInput {
                what: "adaptive GTAO",
                problem: "the experiment rebuilds normals from depth; pass normals: None".into(),
            });
        }
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let mips = pyramid(graph, w, h);
        let mips = self.add_prefilter(graph, inputs, mips, settings)?;
        let base_settings = GtaoSettings {
            quality: GtaoQuality::Low,
            ..*settings
        };
        let base = graph.create_image("gtao base", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let (base, _) = self.add_main(graph, inputs, &base_settings, mips, base, None)?;
        let (imp, counter) = self.importance.add_importance_sized(
            graph,
            base,
            4,
            (w.div_ceil(4), h.div_ceil(4)),
            inputs.queue,
        )?;

        let (slices, steps) = settings.slices_steps();
        let normal_mode = checked.normal_mode(settings.normal_quality);
        // The source's constants; WORLD_NORMALS, which this variant lacks,
        // is false for depth-only inputs and ignored.
        let spec = main_spec(inputs, settings, slices as i32, steps, normal_mode);
        let pipe = self.pipelines.get(Module::GtaoAdaptive, &spec)?;
        // gtao's layout, which gtao_adaptive shares.
        let push = main_push(inputs, settings, 0, 1);
        let noise = graph.import_shared(
            "gtao blue noise",
            &self.noise.image,
            Access::ComputeSampledRead,
        );
        let raw = graph.create_image("gtao ao", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let mut p = graph.add_pass("gtao adaptive", inputs.queue);
        p.sampled(iface::gtao::binding::DEPTH_MIPS, mips)
            .sampled(iface::gtao::binding::DEPTH_TEX, inputs.depth)
            .sampled(iface::gtao::binding::NOISE_TEX, noise)
            .sampled(iface::gtao::binding::IMPORTANCE_TEX, imp)
            .storage_buffer_read(iface::gtao::binding::LOAD_COUNTER, counter);
        let raw = p.storage(iface::gtao::binding::AO_OUT, raw);
        p.dispatch(&pipe, &push, pipe.groups_for(w, h, 1));
        self.add_denoise(graph, inputs, settings, raw, checked.output_format, (w, h))
    }

    /// Full-directional GTAO that also writes bent normals into `bent`
    /// (R8G8B8A8_UNORM: view-space direction · 0.5 + 0.5, visibility in
    /// alpha, before the denoiser). Returns (output, bent).
    pub fn add_with_bent_normals(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
        bent: ImageHandle,
    ) -> Result<(ImageHandle, ImageHandle)> {
        settings.validate()?;
        let checked = inputs.check(graph)?;
        let bd = graph.input_desc(bent, "bent normal image")?;
        if bd.format != vk::Format::R8G8B8A8_UNORM
            || (bd.extent.width, bd.extent.height) != (checked.width, checked.height)
        {
            return Err(Error::InvalidInput {
                what: "bent normal image",
                problem: format!(
                    "it is {:?} {}x{}; give R8G8B8A8_UNORM at the depth's size",
                    bd.format, bd.extent.width, bd.extent.height
                ),
            });
        }
        let (w, h) = (checked.width, checked.height);
        let mips = pyramid(graph, w, h);
        let mips = self.add_prefilter(graph, inputs, mips, settings)?;
        let raw = graph.create_image("gtao ao", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let (raw, bent) = self.add_main(graph, inputs, settings, mips, raw, Some(bent))?;
        let out = self.add_denoise(graph, inputs, settings, raw, checked.output_format, (w, h))?;
        Ok((out, bent.unwrap_or(raw)))
    }
}
