//! Temporal GTAO: one slice a frame, accumulated in a history this node
//! keeps, reprojected and rejected where the surface changed.

use super::{
    main_push, main_spec, pyramid, Gtao, GtaoSettings, History, GTAO_DISOCCLUSION_TOLERANCE,
};
use crate::ao::inputs::AoInputs;
use crate::error::{Error, Result};
use crate::exec::SpecConstants;
use crate::graph::{Access, FrameGraph, ImageDesc, ImageHandle, Subresources};
use crate::shader::interface as iface;
use crate::shader::Module;
use ash::vk;

impl Gtao {
    /// Temporal GTAO: one slice per frame (cycling through the preset's
    /// slices with the frame index), accumulated with the history kept by
    /// this node, reprojected with the caller's motion vectors (RG16F or
    /// RG32F, pixels from the previous frame to this one; `None` for a still
    /// camera) and rejected where the surface changed. Then the denoiser.
    pub fn add_temporal(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
        motion: Option<ImageHandle>,
    ) -> Result<ImageHandle> {
        settings.validate()?;
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let (slices, steps) = settings.quality.slices_steps();
        let queue = inputs.queue;
        let mips = pyramid(graph, w, h);
        let mips = self.add_prefilter(graph, inputs, mips, settings)?;

        // This frame's slice.
        let normal_mode = checked.normal_mode(settings.normal_quality);
        let module = if inputs.normals.is_some() {
            Module::GtaoTemporalNormals
        } else {
            Module::GtaoTemporal
        };
        let spec = main_spec(inputs, settings, 1, steps, normal_mode);
        let pipe = self.pipelines.get(module, &spec)?;
        let push = main_push(inputs, settings, inputs.frame % slices, slices);
        let noise = graph.import_shared(
            "gtao blue noise",
            &self.noise.image,
            Access::ComputeSampledRead,
        );
        let current = graph.create_image(
            "gtao slice",
            ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM),
        );
        let mut p = graph.add_pass("gtao slice", queue);
        p.sampled(iface::gtao::binding::DEPTH_MIPS, mips)
            .sampled(iface::gtao::binding::DEPTH_TEX, inputs.depth)
            .sampled(iface::gtao::binding::NOISE_TEX, noise);
        if let Some(n) = inputs.normals {
            p.sampled(iface::gtao::binding::NORMAL_TEX, n.image);
        }
        let current = p.storage(iface::gtao::binding::AO_OUT, current);
        p.dispatch(&pipe, &push, pipe.groups_for(w, h, 1));

        // History: read last frame's image, write the other.
        let mut guard = self
            .history
            .lock()
            .map_err(|_| Error::Poisoned("GTAO history"))?;
        if guard.as_ref().map(|hst| hst.size) != Some((w, h)) {
            let make = |i: usize| {
                crate::gpu::Image::new(
                    &self.gpu,
                    &format!("vkao gtao history {i}"),
                    ImageDesc::new_2d(w, h, vk::Format::R16G16B16A16_SFLOAT),
                    vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED,
                )
            };
            // Frames in flight that still read the old history hold shares
            // of its memory (import_shared), so replacing it needs no wait.
            *guard = Some(History {
                size: (w, h),
                images: [make(0)?, make(1)?],
                last: [Access::Nothing; 2],
                written: 1,
                frames: 0,
            });
        }
        let hist = guard.as_mut().ok_or(Error::Poisoned("GTAO history"))?;
        let (read_i, write_i) = (hist.written, 1 - hist.written);
        let reset = hist.frames == 0;
        let prev = graph.import_shared(
            "gtao history (previous)",
            &hist.images[read_i],
            if reset {
                Access::Nothing
            } else {
                hist.last[read_i]
            },
        );
        let next = graph.import_shared("gtao history", &hist.images[write_i], hist.last[write_i]);
        let read_last = if reset {
            hist.last[read_i]
        } else {
            Access::ComputeSampledRead
        };
        hist.last[write_i] = Access::ComputeStorageWrite;
        hist.last[read_i] = read_last;
        hist.written = write_i;
        hist.frames += 1;
        drop(guard);

        let acc_module = if motion.is_some() {
            Module::GtaoAccumulateMotion
        } else {
            Module::GtaoAccumulate
        };
        let acc = self.pipelines.get(acc_module, &SpecConstants::new())?;
        // Both variants have gtao_accumulate's interface; MOTION comes from
        // the one that has it.
        let acc_push = iface::gtao_accumulate::Push {
            window: slices as f32,
            tolerance: GTAO_DISOCCLUSION_TOLERANCE,
            reset: if reset { 1.0 } else { 0.0 },
        };
        let raw = graph.create_image("gtao ao", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let mut p = graph.add_pass("gtao accumulate", queue);
        p.sampled(iface::gtao_accumulate::binding::CURRENT, current)
            .sampled_range(
                iface::gtao_accumulate::binding::DISTANCE_TEX,
                mips,
                Subresources::mip(0),
            );
        if reset {
            // With no history yet the shader's history binding reads
            // `current` (ignored through `reset`), which the pass already
            // declares.
            p.sampled_again(iface::gtao_accumulate::binding::HISTORY, current);
        } else {
            p.sampled(iface::gtao_accumulate::binding::HISTORY, prev);
        }
        if let Some(m) = motion {
            p.sampled(iface::gtao_accumulate::binding::MOTION, m);
        }
        // The history lives on in this node, not in the graph's handles.
        let _history = p.storage(iface::gtao_accumulate::binding::HISTORY_OUT, next);
        let raw = p.storage(iface::gtao_accumulate::binding::AO_OUT, raw);
        p.dispatch(&acc, &acc_push, acc.groups_for(w, h, 1));
        self.add_denoise(graph, inputs, settings, raw, checked.output_format, (w, h))
    }
}
