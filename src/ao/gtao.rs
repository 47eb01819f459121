//! GTAO (Jimenez et al. 2016, after Intel's XeGTAO) as frame-graph nodes:
//! depth pyramid prefilter → horizon search per slice with the analytic
//! inner integral → edge-aware spatial denoise (1 to 3 passes).

use super::inputs::{AoInputs, NormalSpace};
use super::NoiseKind;
use crate::exec::{PipelineSet, SpecConstants};
use crate::graph::{Access, Binding, FrameGraph, ImageDesc, ImageHandle, Subresources};
use crate::reference::normals::NormalQuality;
use crate::{Error, Gpu, Result};
use ash::vk;

/// XeGTAO's presets: slices × steps per side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GtaoQuality {
    /// 1 slice × 2 steps.
    Low,
    /// 2 × 2.
    Medium,
    /// 3 × 3.
    High,
    /// 9 × 3.
    Ultra,
}

impl GtaoQuality {
    /// Every preset.
    pub const ALL: [GtaoQuality; 4] = [
        GtaoQuality::Low,
        GtaoQuality::Medium,
        GtaoQuality::High,
        GtaoQuality::Ultra,
    ];
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            GtaoQuality::Low => "low",
            GtaoQuality::Medium => "medium",
            GtaoQuality::High => "high",
            GtaoQuality::Ultra => "ultra",
        }
    }
    /// (slices, steps per side).
    pub fn slices_steps(self) -> (u32, u32) {
        match self {
            GtaoQuality::Low => (1, 2),
            GtaoQuality::Medium => (2, 2),
            GtaoQuality::High => (3, 3),
            GtaoQuality::Ultra => (9, 3),
        }
    }
}

impl std::str::FromStr for GtaoQuality {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        super::parse_named(s, &GtaoQuality::ALL, GtaoQuality::name, "GTAO quality")
    }
}

/// Every GTAO setting; defaults are XeGTAO's unless noted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GtaoSettings {
    /// Slices × steps preset.
    pub quality: GtaoQuality,
    /// World-space radius. Default 0.5.
    pub radius: f32,
    /// Fraction of the radius over which samples fade out. Default 0.615.
    pub falloff_range: f32,
    /// Power distributing steps along a slice (more near the centre). Default 2.0.
    pub sample_distribution_power: f32,
    /// How much faster thin occluders (large depth difference) fade. Default 0.
    pub thin_occluder_compensation: f32,
    /// Power applied to the final visibility. Default 2.2.
    pub final_value_power: f32,
    /// Pixels of offset below which the depth MIP 0 is used (log2 scale). Default 3.3.
    pub depth_mip_sampling_offset: f32,
    /// Denoise passes, 1 to 3. Default 1.
    pub denoise_passes: u32,
    /// Weight of the centre in the denoiser (XeGTAO's blur beta). Default 1.2.
    pub denoise_blur_beta: f32,
    /// Noise rotating slices and offsetting steps. Default interleaved gradient.
    pub noise: NoiseKind,
    /// Normal reconstruction when no normal buffer is given. Default high.
    pub normal_quality: NormalQuality,
    /// Albedo for the multi-bounce approximation (Jimenez et al. 2016),
    /// applied on the output; `None` (default) leaves single-bounce AO.
    pub multi_bounce_albedo: Option<f32>,
}

impl GtaoSettings {
    /// A preset with the defaults.
    pub fn preset(quality: GtaoQuality) -> Self {
        Self {
            quality,
            radius: 0.5,
            falloff_range: 0.615,
            sample_distribution_power: 2.0,
            thin_occluder_compensation: 0.0,
            final_value_power: 2.2,
            depth_mip_sampling_offset: 3.3,
            denoise_passes: 1,
            denoise_blur_beta: 1.2,
            noise: NoiseKind::InterleavedGradient,
            normal_quality: NormalQuality::High,
            multi_bounce_albedo: None,
        }
    }

    /// Checks every value, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        if let Some(a) = self.multi_bounce_albedo {
            if !a.is_finite() || !(0.0..=1.0).contains(&a) {
                return Err(Error::InvalidInput {
                    what: "GTAO multi-bounce albedo",
                    problem: format!("{a} must be in [0, 1]"),
                });
            }
        }
        let bad = |what: &'static str, problem: String| Err(Error::InvalidInput { what, problem });
        for (what, v) in [
            ("GTAO radius", self.radius),
            (
                "GTAO sample distribution power",
                self.sample_distribution_power,
            ),
            ("GTAO final value power", self.final_value_power),
            ("GTAO denoise blur beta", self.denoise_blur_beta),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return bad(what, format!("{v} must be a finite number above zero"));
            }
        }
        if !self.falloff_range.is_finite() || !(0.01..=1.0).contains(&self.falloff_range) {
            return bad(
                "GTAO falloff range",
                format!("{} must be in [0.01, 1]", self.falloff_range),
            );
        }
        if !self.thin_occluder_compensation.is_finite()
            || !(0.0..=0.7).contains(&self.thin_occluder_compensation)
        {
            return bad(
                "GTAO thin occluder compensation",
                format!("{} must be in [0, 0.7]", self.thin_occluder_compensation),
            );
        }
        if !self.depth_mip_sampling_offset.is_finite()
            || !(0.0..=30.0).contains(&self.depth_mip_sampling_offset)
        {
            return bad(
                "GTAO depth MIP sampling offset",
                format!("{} must be in [0, 30]", self.depth_mip_sampling_offset),
            );
        }
        if !(1..=3).contains(&self.denoise_passes) {
            return bad(
                "GTAO denoise passes",
                format!("{} is outside 1..=3", self.denoise_passes),
            );
        }
        Ok(())
    }
}

impl Default for GtaoSettings {
    fn default() -> Self {
        Self::preset(GtaoQuality::High)
    }
}

/// Depth pyramid levels (XeGTAO keeps five).
pub const GTAO_MIPS: u32 = 5;

/// The GTAO nodes, their pipelines and noise.
#[derive(Debug)]
pub struct Gtao {
    gpu: Gpu,
    pipelines: PipelineSet,
    noise: super::noise_texture::BlueNoiseImage,
    history: std::sync::Mutex<Option<History>>,
}

/// The temporal mode's two history images, written in turn, kept across
/// frames with the access each was last left in.
#[derive(Debug)]
struct History {
    size: (u32, u32),
    images: [crate::gpu::Image; 2],
    last: [Access; 2],
    /// Index of the image the previous frame wrote.
    written: usize,
    frames: u64,
}

/// Relative change of view distance beyond which history is rejected.
pub const GTAO_DISOCCLUSION_TOLERANCE: f32 = 0.05;

impl Gtao {
    /// Builds the noise texture; pipelines are built on first use.
    pub fn new(gpu: &Gpu) -> Result<Self> {
        let noise = super::noise_texture::BlueNoiseImage::new(gpu, "vkao gtao blue noise", 0x67a0)?;
        Ok(Self {
            gpu: gpu.clone(),
            pipelines: PipelineSet::new(gpu),
            noise,
            history: std::sync::Mutex::new(None),
        })
    }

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
            "gtao_temporal_normals"
        } else {
            "gtao_temporal"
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
            "gtao_accumulate_motion"
        } else {
            "gtao_accumulate"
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
        self.add_denoise(graph, inputs, settings, raw, checked.output_module, (w, h))
    }

    /// The denoise passes, the last writing the output.
    fn add_denoise(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
        raw: ImageHandle,
        output_module: &str,
        (w, h): (u32, u32),
    ) -> Result<ImageHandle> {
        let spare = graph.create_image(
            "gtao denoised",
            ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM),
        );
        let out_module = match output_module {
            "blur_r8" => "gtao_denoise_r8",
            "blur_r16f" => "gtao_denoise_r16f",
            _ => "gtao_denoise_alpha",
        };
        let (mut src, mut dst) = (raw, spare);
        for pass in 0..settings.denoise_passes {
            let last = pass + 1 == settings.denoise_passes;
            let (module, target) = if last {
                (out_module, inputs.output)
            } else {
                ("gtao_denoise", dst)
            };
            let pipe = self.pipelines.get(module, &SpecConstants::new())?;
            let albedo = settings.multi_bounce_albedo.unwrap_or(-1.0);
            let push: Vec<u8> = [settings.denoise_blur_beta, albedo]
                .iter()
                .flat_map(|f| f.to_le_bytes())
                .collect();
            let mut p = graph.add_pass(&format!("gtao denoise {}", pass + 1), inputs.queue);
            p.read(src, Access::ComputeSampledRead);
            let out = p.write(target, Access::ComputeStorageWrite);
            let s = src;
            p.record(move |ctx| {
                ctx.dispatch(
                    &pipe,
                    &[Binding::sampled(0, s), Binding::storage(1, out)],
                    &push,
                    pipe.groups_for(w, h, 1),
                )
            });
            if last {
                return Ok(out);
            }
            dst = src;
            src = out;
        }
        unreachable_output()
    }

    /// The noise as the shader reads it.
    pub fn noise_texture(&self) -> crate::reference::ssao::NoiseTexture {
        self.noise.texture()
    }

    /// Pixel offset into the noise for `frame`.
    pub fn noise_offset(frame: u32) -> (u32, u32) {
        super::noise_texture::noise_offset(frame)
    }

    /// The whole chain; returns the output's new version.
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
    ) -> Result<ImageHandle> {
        settings.validate()?;
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let mips = pyramid(graph, w, h);
        let mips = self.add_prefilter(graph, inputs, mips, settings)?;
        let raw = graph.create_image("gtao ao", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let raw = self.add_main(graph, inputs, settings, mips, raw)?;
        self.add_denoise(graph, inputs, settings, raw, checked.output_module, (w, h))
    }

    /// Depth pyramid node(s): level 0 from hardware depth, then each level.
    pub fn add_prefilter(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        mut mips: ImageHandle,
        settings: &GtaoSettings,
    ) -> Result<ImageHandle> {
        let desc = graph.image_desc(mips).ok_or(Error::InvalidInput {
            what: "depth pyramid",
            problem: "not an image of this graph".into(),
        })?;
        let cam = inputs.camera;
        let [rz, rw] = cam.linearize_rows();
        let (w, h) = (desc.extent.width, desc.extent.height);
        let falloff = settings.radius * settings.falloff_range;
        let push: Vec<u8> = rz
            .to_array()
            .iter()
            .chain(rw.to_array().iter())
            .chain(
                [
                    1.0 / w as f32,
                    1.0 / h as f32,
                    cam.forward_sign(),
                    cam.sky_depth(),
                    falloff,
                ]
                .iter(),
            )
            .flat_map(|f| f.to_le_bytes())
            .collect();
        for level in 0..desc.mip_levels {
            let first = level == 0;
            let pipe = self
                .pipelines
                .get("gtao_prefilter", &SpecConstants::new().bool(0, first))?;
            let mut push = push.clone();
            push.resize(pipe.reflection().push_constant_size as usize, 0);
            let e = desc.mip_extent(level);
            let mut p = graph.add_pass(&format!("gtao depth mip {level}"), inputs.queue);
            let src_depth = inputs.depth;
            let prev = mips;
            if first {
                p.read(src_depth, Access::ComputeSampledRead);
            } else {
                p.read_range(
                    prev,
                    Access::ComputeSampledRead,
                    Subresources::mip(level - 1),
                );
            }
            let out = p.write_range(prev, Access::ComputeStorageWrite, Subresources::mip(level));
            p.record(move |ctx| {
                let src = if first {
                    Binding::sampled(0, src_depth)
                } else {
                    Binding::sampled_range(0, prev, Subresources::mip(level - 1))
                };
                ctx.dispatch(
                    &pipe,
                    &[
                        src,
                        Binding::storage_range(1, out, Subresources::mip(level)),
                    ],
                    &push,
                    pipe.groups_for(e.width, e.height, 1),
                )
            });
            mips = out;
        }
        Ok(mips)
    }

    /// The horizon-search node.
    pub fn add_main(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
        mips: ImageHandle,
        out: ImageHandle,
    ) -> Result<ImageHandle> {
        Ok(self
            .add_main_with(graph, inputs, settings, mips, out, None)?
            .0)
    }

    /// The horizon-search node, optionally also writing bent normals.
    fn add_main_with(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
        mips: ImageHandle,
        out: ImageHandle,
        bent: Option<ImageHandle>,
    ) -> Result<(ImageHandle, Option<ImageHandle>)> {
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let (slices, steps) = settings.quality.slices_steps();
        let normal_mode = checked
            .normal_encoding
            .map(|e| e.shader_mode())
            .unwrap_or(settings.normal_quality.shader_mode());
        let module = match (inputs.normals.is_some(), bent.is_some()) {
            (false, false) => "gtao",
            (true, false) => "gtao_normals",
            (false, true) => "gtao_bent",
            (true, true) => "gtao_bent_normals",
        };
        let spec = main_spec(inputs, settings, slices as i32, steps, normal_mode);
        let pipe = self.pipelines.get(module, &spec)?;
        let push = main_push(inputs, settings, w, h, 0, 1);
        let noise = graph.import_shared(
            "gtao blue noise",
            &self.noise.image,
            Access::ComputeSampledRead,
        );
        let (depth, normals) = (inputs.depth, inputs.normals.map(|n| n.image));
        let mut p = graph.add_pass("gtao", inputs.queue);
        p.read(mips, Access::ComputeSampledRead)
            .read(depth, Access::ComputeSampledRead)
            .read(noise, Access::ComputeSampledRead);
        if let Some(n) = normals {
            p.read(n, Access::ComputeSampledRead);
        }
        let out = p.write(out, Access::ComputeStorageWrite);
        let bent = bent.map(|b| p.write(b, Access::ComputeStorageWrite));
        p.record(move |ctx| {
            let mut b = vec![
                Binding::sampled(0, mips),
                Binding::sampled(1, depth),
                Binding::storage(3, out),
                Binding::sampled(4, noise),
            ];
            if let Some(n) = normals {
                b.push(Binding::sampled(2, n));
            }
            if let Some(bn) = bent {
                b.push(Binding::storage(6, bn));
            }
            ctx.dispatch(&pipe, &b, &push, pipe.groups_for(w, h, 1))
        });
        Ok((out, bent))
    }

    /// The adaptive preset (an experiment beyond the anchors): a one-slice
    /// base pass, CACAO's importance map over 4×4 blocks of it with its load
    /// counter, then a pass spending 1 to `settings.quality`'s slice count
    /// per pixel by importance (steps as in the preset), then the denoiser.
    pub fn add_adaptive(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
        cacao: &super::Cacao,
    ) -> Result<ImageHandle> {
        settings.validate()?;
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let mips = pyramid(graph, w, h);
        let mips = self.add_prefilter(graph, inputs, mips, settings)?;
        let base_settings = GtaoSettings {
            quality: GtaoQuality::Low,
            ..*settings
        };
        let base = graph.create_image("gtao base", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let base = self.add_main(graph, inputs, &base_settings, mips, base)?;
        let (imp, counter) = cacao.add_importance_sized(
            graph,
            base,
            4,
            (w.div_ceil(4), h.div_ceil(4)),
            inputs.queue,
        )?;

        let (slices, steps) = settings.quality.slices_steps();
        let normal_mode = checked
            .normal_encoding
            .map(|e| e.shader_mode())
            .unwrap_or(settings.normal_quality.shader_mode());
        if inputs.normals.is_some() {
            return Err(Error::InvalidInput {
                what: "adaptive GTAO",
                problem: "the experiment rebuilds normals from depth; pass normals: None".into(),
            });
        }
        let spec = SpecConstants::new()
            .i32(0, slices as i32)
            .i32(1, steps as i32)
            .i32(2, normal_mode)
            .bool(4, inputs.camera.is_orthographic())
            .bool(5, settings.noise == NoiseKind::Blue);
        let pipe = self.pipelines.get("gtao_adaptive", &spec)?;
        let mut push = main_push(inputs, settings, w, h, 0, 1);
        // misc.w carries the adaptive limit in this variant (CACAO's default).
        push[124..128].copy_from_slice(&0.45f32.to_le_bytes());
        let noise = graph.import_shared(
            "gtao blue noise",
            &self.noise.image,
            Access::ComputeSampledRead,
        );
        let raw = graph.create_image("gtao ao", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let depth = inputs.depth;
        let mut p = graph.add_pass("gtao adaptive", inputs.queue);
        p.read(mips, Access::ComputeSampledRead)
            .read(depth, Access::ComputeSampledRead)
            .read(noise, Access::ComputeSampledRead)
            .read(imp, Access::ComputeSampledRead)
            .read_buffer(counter, Access::ComputeStorageRead);
        let raw = p.write(raw, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            let b = [
                Binding::sampled(0, mips),
                Binding::sampled(1, depth),
                Binding::storage(3, raw),
                Binding::sampled(4, noise),
                Binding::sampled(7, imp),
                Binding::StorageBuffer {
                    binding: 8,
                    buffer: counter,
                },
            ];
            ctx.dispatch(&pipe, &b, &push, pipe.groups_for(w, h, 1))
        });
        self.add_denoise(graph, inputs, settings, raw, checked.output_module, (w, h))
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
        let bd = graph.image_desc(bent).ok_or(Error::InvalidInput {
            what: "bent normal image",
            problem: "not an image of this graph".into(),
        })?;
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
        let (raw, bent) = self.add_main_with(graph, inputs, settings, mips, raw, Some(bent))?;
        let out = self.add_denoise(graph, inputs, settings, raw, checked.output_module, (w, h))?;
        Ok((out, bent.unwrap_or(raw)))
    }
}

fn unreachable_output() -> Result<ImageHandle> {
    Err(Error::InvalidInput {
        what: "GTAO denoise passes",
        problem: "at least one pass is needed".into(),
    })
}

/// Push constants of glsl/gtao.comp.
/// Specialization of glsl/gtao.comp.
fn main_spec(
    inputs: &AoInputs,
    settings: &GtaoSettings,
    slices: i32,
    steps: u32,
    normal_mode: i32,
) -> SpecConstants {
    SpecConstants::new()
        .i32(0, slices)
        .i32(1, steps as i32)
        .i32(2, normal_mode)
        .bool(
            3,
            inputs
                .normals
                .is_some_and(|n| n.space == NormalSpace::World),
        )
        .bool(4, inputs.camera.is_orthographic())
        .bool(5, settings.noise == NoiseKind::Blue)
}

/// The depth pyramid image: five levels, fewer for tiny images.
fn pyramid(graph: &mut FrameGraph<'_>, w: u32, h: u32) -> ImageHandle {
    graph.create_image(
        "gtao depth pyramid",
        ImageDesc::new_2d(w, h, vk::Format::R16_SFLOAT).with_mips_up_to(GTAO_MIPS),
    )
}

/// `slice_index` / `cycle`: the temporal mode's slice of this frame and the
/// number of slices it cycles through (0 / 1 for full-directional).
pub(crate) fn main_push(
    inputs: &AoInputs,
    s: &GtaoSettings,
    w: u32,
    h: u32,
    slice_index: u32,
    cycle: u32,
) -> Vec<u8> {
    let cam = &inputs.camera;
    let [px, py, pzw] = cam.shader_coefficients();
    let m = cam.normal_matrix().transpose();
    let (ox, oy) = Gtao::noise_offset(inputs.frame);
    let v: Vec<f32> = [
        [px[0], px[1], px[2], 1.0 / w as f32],
        [py[0], py[1], py[2], 1.0 / h as f32],
        pzw,
        [m.x_axis.x, m.x_axis.y, m.x_axis.z, s.radius],
        [m.y_axis.x, m.y_axis.y, m.y_axis.z, s.falloff_range],
        [
            m.z_axis.x,
            m.z_axis.y,
            m.z_axis.z,
            s.sample_distribution_power,
        ],
        [
            s.thin_occluder_compensation,
            s.final_value_power,
            s.depth_mip_sampling_offset,
            (ox + oy * 256) as f32,
        ],
        [
            slice_index as f32,
            cam.sky_depth(),
            cam.forward_sign(),
            cycle as f32,
        ],
    ]
    .concat();
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}
