//! Temporal GTAO: one slice a frame, accumulated in a history this node
//! keeps, reprojected and rejected where the surface changed.

use super::{
    main_push, main_spec, pyramid, Gtao, GtaoSettings, History, GTAO_DISOCCLUSION_TOLERANCE,
};
use crate::ao::inputs::AoInputs;
use crate::exec::SpecConstants;
use crate::graph::{Access, Binding, FrameGraph, ImageDesc, ImageHandle, Subresources};
use crate::shader::Module;
use crate::{Error, Result};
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
        let normal_mode = checked
            .normal_encoding
            .map(|e| e.shader_mode())
            .unwrap_or(settings.normal_quality.shader_mode());
        let module = if inputs.normals.is_some() {
            Module::GtaoTemporalNormals
        } else {
            Module::GtaoTemporal
        };
        let spec = main_spec(inputs, settings, 1, steps, normal_mode);
        let pipe = self.pipelines.get(module, &spec)?;
        let push = main_push(inputs, settings, w, h, inputs.frame % slices, slices);
        let noise = graph.import_shared(
            "gtao blue noise",
            &self.noise.image,
            Access::ComputeSampledRead,
        );
        let current = graph.create_image(
            "gtao slice",
            ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM),
        );
        let (depth, normals) = (inputs.depth, inputs.normals.map(|n| n.image));
        let mut p = graph.add_pass("gtao slice", queue);
        p.read(mips, Access::ComputeSampledRead)
            .read(depth, Access::ComputeSampledRead)
            .read(noise, Access::ComputeSampledRead);
        if let Some(n) = normals {
            p.read(n, Access::ComputeSampledRead);
        }
        let current = p.write(current, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            let mut b = vec![
                Binding::sampled(0, mips),
                Binding::sampled(1, depth),
                Binding::storage(3, current),
                Binding::sampled(4, noise),
            ];
            if let Some(n) = normals {
                b.push(Binding::sampled(2, n));
            }
            ctx.dispatch(&pipe, &b, &push, pipe.groups_for(w, h, 1))
        });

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
        let acc_push: Vec<u8> = [
            slices as f32,
            settings.final_value_power,
            GTAO_DISOCCLUSION_TOLERANCE,
            if reset { 1.0 } else { 0.0 },
        ]
        .iter()
        .flat_map(|f| f.to_le_bytes())
        .collect();
        let raw = graph.create_image("gtao ao", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let mut p = graph.add_pass("gtao accumulate", queue);
        p.read(current, Access::ComputeSampledRead).read_range(
            mips,
            Access::ComputeSampledRead,
            Subresources::mip(0),
        );
        // With no history yet the shader's history binding reads `current`
        // (ignored through `reset`), which the pass already declares.
        let prev = if reset { None } else { Some(prev) };
        if let Some(prv) = prev {
            p.read(prv, Access::ComputeSampledRead);
        }
        if let Some(m) = motion {
            p.read(m, Access::ComputeSampledRead);
        }
        let next = p.write(next, Access::ComputeStorageWrite);
        let raw = p.write(raw, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            let mut b = vec![
                Binding::sampled(0, current),
                Binding::sampled(1, prev.unwrap_or(current)),
                Binding::storage(3, next),
                Binding::storage(4, raw),
                Binding::sampled_range(5, mips, Subresources::mip(0)),
            ];
            if let Some(m) = motion {
                b.push(Binding::sampled(2, m));
            }
            ctx.dispatch(&acc, &b, &acc_push, acc.groups_for(w, h, 1))
        });
        self.add_denoise(graph, inputs, settings, raw, checked.output_format, (w, h))
    }
}
