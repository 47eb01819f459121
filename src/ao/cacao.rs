//! AMD FidelityFX CACAO (after Intel ASSAO) as separate frame-graph nodes:
//! de-interleave → depth MIPs → SSAO per layer → importance map (A, B and
//! the load counter) → adaptive pass → edge-aware blur → apply. Each node is
//! its own named pass, and by default the chain runs on the async-compute lane.

use super::inputs::{AoInputs, NormalSpace};
use crate::exec::{PipelineSet, SpecConstants};
use crate::graph::{
    Access, Binding, BufferDesc, FrameGraph, ImageDesc, ImageHandle, QueueClass, Subresources,
};
use crate::reference::normals::NormalQuality;
use crate::{Error, Gpu, Result};
use ash::vk;

/// The five FidelityFX quality presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CacaoQuality {
    /// 3 tap pairs on two of the four layers (a checkerboard), no MIPs.
    Lowest,
    /// 3 tap pairs, no MIPs.
    Low,
    /// 5 tap pairs, depth MIPs.
    Medium,
    /// 12 tap pairs, depth MIPs.
    High,
    /// 5 base tap pairs plus up to 27 more where the importance map asks.
    Highest,
}

impl CacaoQuality {
    /// Every preset.
    pub const ALL: [CacaoQuality; 5] = [
        CacaoQuality::Lowest,
        CacaoQuality::Low,
        CacaoQuality::Medium,
        CacaoQuality::High,
        CacaoQuality::Highest,
    ];
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            CacaoQuality::Lowest => "lowest",
            CacaoQuality::Low => "low",
            CacaoQuality::Medium => "medium",
            CacaoQuality::High => "high",
            CacaoQuality::Highest => "highest",
        }
    }
}

impl std::str::FromStr for CacaoQuality {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        super::parse_named(s, &CacaoQuality::ALL, CacaoQuality::name, "CACAO quality")
    }
}

/// Every CACAO setting; the defaults are FidelityFX CACAO's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CacaoSettings {
    /// The preset (taps, layers, MIPs, adaptive).
    pub quality: CacaoQuality,
    /// World-space radius. Default 1.2.
    pub radius: f32,
    /// Multiplier of the obscurance (scaled by 4.3 as in ASSAO). Default 1.0.
    pub shadow_multiplier: f32,
    /// Power applied to the occlusion. Default 1.5.
    pub shadow_power: f32,
    /// Largest occlusion written. Default 0.98.
    pub shadow_clamp: f32,
    /// Horizon angle threshold h subtracted from n·d/|d| (removes false
    /// occlusion on tessellated surfaces). Default 0.06.
    pub horizon_angle_threshold: f32,
    /// Distance where AO starts fading out. Default 50.
    pub fade_out_from: f32,
    /// Distance where AO is gone. Default 300.
    pub fade_out_to: f32,
    /// Average importance above which the adaptive budget is scaled down. Default 0.45.
    pub adaptive_quality_limit: f32,
    /// Edge-aware blur passes per layer (0 to 8). Default 2.
    pub blur_pass_count: u32,
    /// How strictly blurs respect depth edges (0 to 1). Default 0.98.
    pub sharpness: f32,
    /// Weight of the four-neighbour detail term. Default 0.5.
    pub detail_shadow_strength: f32,
    /// Normal reconstruction when no normal buffer is given. Default high.
    pub normal_quality: NormalQuality,
    /// Compute AO at half resolution and upsample it (bilateral 5×5) to
    /// the output. Default off.
    pub half_resolution: bool,
}

impl Default for CacaoSettings {
    fn default() -> Self {
        Self::preset(CacaoQuality::High)
    }
}

/// What a preset means for the passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CacaoShape {
    /// Tap pairs of the base pass.
    pub tap_pairs: u32,
    /// Depth MIP levels per layer.
    pub mips: u32,
    /// 1: all four layers; 3: layers 0 and 3.
    pub layer_step: u32,
    /// Whether the importance map and adaptive pass run.
    pub adaptive: bool,
}

impl CacaoQuality {
    /// The passes' shape for this preset.
    pub fn shape(self) -> CacaoShape {
        let (tap_pairs, mips, layer_step, adaptive) = match self {
            CacaoQuality::Lowest => (3, 1, 3, false),
            CacaoQuality::Low => (3, 1, 1, false),
            CacaoQuality::Medium => (5, 4, 1, false),
            CacaoQuality::High => (12, 4, 1, false),
            CacaoQuality::Highest => (5, 4, 1, true),
        };
        CacaoShape {
            tap_pairs,
            mips,
            layer_step,
            adaptive,
        }
    }

    /// Layers the preset computes.
    pub fn layers(self) -> Vec<u32> {
        (0..4).step_by(self.shape().layer_step as usize).collect()
    }
}

impl CacaoSettings {
    /// A preset with FidelityFX's defaults.
    pub fn preset(quality: CacaoQuality) -> Self {
        Self {
            quality,
            radius: 1.2,
            shadow_multiplier: 1.0,
            shadow_power: 1.5,
            shadow_clamp: 0.98,
            horizon_angle_threshold: 0.06,
            fade_out_from: 50.0,
            fade_out_to: 300.0,
            adaptive_quality_limit: 0.45,
            blur_pass_count: 2,
            sharpness: 0.98,
            detail_shadow_strength: 0.5,
            normal_quality: if matches!(quality, CacaoQuality::Lowest | CacaoQuality::Low) {
                NormalQuality::Medium
            } else {
                NormalQuality::High
            },
            half_resolution: false,
        }
    }

    /// 2 in half-resolution mode, else 1.
    pub fn stride(&self) -> u32 {
        if self.half_resolution {
            2
        } else {
            1
        }
    }

    /// The factor the obscurance is multiplied by: ASSAO scales the
    /// user-facing shadow multiplier by 4.3, so 1.0 gives its intended look.
    pub fn shadow_strength(&self) -> f32 {
        (self.shadow_multiplier * 4.3).clamp(0.0, 10.0)
    }

    /// Checks every value, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &'static str, problem: String| Err(Error::InvalidInput { what, problem });
        for (what, v) in [
            ("CACAO radius", self.radius),
            ("CACAO shadow multiplier", self.shadow_multiplier),
            ("CACAO shadow power", self.shadow_power),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return bad(what, format!("{v} must be a finite number above zero"));
            }
        }
        for (what, v) in [
            ("CACAO shadow clamp", self.shadow_clamp),
            ("CACAO sharpness", self.sharpness),
            (
                "CACAO horizon angle threshold",
                self.horizon_angle_threshold,
            ),
            ("CACAO adaptive quality limit", self.adaptive_quality_limit),
        ] {
            if !v.is_finite() || !(0.0..=1.0).contains(&v) {
                return bad(what, format!("{v} must be in [0, 1]"));
            }
        }
        if !self.detail_shadow_strength.is_finite()
            || !(0.0..=5.0).contains(&self.detail_shadow_strength)
        {
            return bad(
                "CACAO detail shadow strength",
                format!("{} must be in [0, 5]", self.detail_shadow_strength),
            );
        }
        if !(self.fade_out_from.is_finite()
            && self.fade_out_to.is_finite()
            && self.fade_out_from >= 0.0
            && self.fade_out_to > self.fade_out_from)
        {
            return bad(
                "CACAO fade out",
                format!(
                    "from {} to {} must satisfy 0 <= from < to",
                    self.fade_out_from, self.fade_out_to
                ),
            );
        }
        if self.blur_pass_count > 8 {
            return bad(
                "CACAO blur pass count",
                format!("{} is more than 8", self.blur_pass_count),
            );
        }
        Ok(())
    }
}

/// The transients of one CACAO evaluation, exposed so tests and tools can
/// inspect each node's output.
#[derive(Debug, Clone, Copy)]
pub struct CacaoImages {
    /// De-interleaved view distance (R16F, 4 layers, half resolution, MIPs).
    pub layers: ImageHandle,
    /// Occlusion + packed edges per layer after the SSAO (and adaptive) pass.
    pub ao: ImageHandle,
    /// Importance map after both blurs (highest preset only).
    pub importance: Option<ImageHandle>,
    /// Taps spent per texel / 32 (highest preset with `debug_taps`).
    pub taps: Option<ImageHandle>,
}

/// The CACAO nodes and their pipelines.
#[derive(Debug)]
pub struct Cacao {
    pipelines: PipelineSet,
}

fn half(v: u32) -> u32 {
    v.div_ceil(2)
}

impl Cacao {
    /// Prepares the pipeline set (pipelines are built on first use).
    pub fn new(gpu: &Gpu) -> Result<Self> {
        Ok(Self {
            pipelines: PipelineSet::new(gpu),
        })
    }

    /// The whole chain; returns the output's new version.
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &CacaoSettings,
    ) -> Result<ImageHandle> {
        let (out, _) = self.add_inspectable(graph, inputs, settings, false)?;
        Ok(out)
    }

    /// The whole chain, also returning the intermediate images (and, with
    /// `debug_taps` at the highest preset, the taps spent per texel).
    pub fn add_inspectable(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &CacaoSettings,
        debug_taps: bool,
    ) -> Result<(ImageHandle, CacaoImages)> {
        settings.validate()?;
        let checked = inputs.check(graph)?;
        let apply_module = match checked.output_module {
            "blur_r8" => "cacao_apply_r8",
            "blur_r16f" => "cacao_apply_r16f",
            _ => "cacao_apply_alpha",
        };
        let (w, h) = (checked.width, checked.height);
        let shape = settings.quality.shape();
        let stride = settings.stride();
        // The resolution the AO is computed at, and its layers' size.
        let (aw, ah) = (w.div_ceil(stride), h.div_ceil(stride));
        let (hw, hh) = (half(aw), half(ah));
        let queue = inputs.queue;
        let layers = graph.create_image(
            "cacao layers",
            ImageDesc::new_2d(hw, hh, vk::Format::R16_SFLOAT)
                .with_layers(4)
                .with_mips_up_to(shape.mips),
        );
        let layers =
            self.add_prepare_strided(graph, inputs, layers, shape.layer_step, stride, queue)?;
        let layers = self.add_mips(graph, layers, shape, queue)?;
        let ao_a = graph.create_image(
            "cacao ao a",
            ImageDesc::new_2d(hw, hh, vk::Format::R8G8_UNORM).with_layers(4),
        );
        let ao_b = graph.create_image(
            "cacao ao b",
            ImageDesc::new_2d(hw, hh, vk::Format::R8G8_UNORM).with_layers(4),
        );
        let (mut ao, mut spare) = (self.add_ssao(graph, inputs, settings, layers, ao_a)?, ao_b);
        let mut importance = None;
        let mut taps = None;
        if shape.adaptive {
            let imp = self.add_importance(graph, ao, shape.layer_step, (aw, ah), queue)?;
            importance = Some(imp.0);
            let taps_img = debug_taps.then(|| {
                graph.create_image(
                    "cacao taps",
                    ImageDesc::new_2d(hw, hh, vk::Format::R8_UNORM).with_layers(4),
                )
            });
            let (adaptive, t) =
                self.add_adaptive(graph, inputs, settings, layers, ao, imp, spare, taps_img)?;
            taps = t;
            spare = ao;
            ao = adaptive;
        }
        for i in 0..settings.blur_pass_count {
            let blurred = self.add_blur(
                graph,
                ao,
                spare,
                settings.sharpness,
                shape.layer_step,
                queue,
                i,
            )?;
            spare = ao;
            ao = blurred;
        }
        let out = if stride == 1 {
            self.add_apply(
                graph,
                ao,
                inputs.output,
                apply_module,
                shape.layer_step,
                (w, h),
                queue,
            )?
        } else {
            let half_vis = graph.create_image(
                "cacao half-resolution ao",
                ImageDesc::new_2d(aw, ah, vk::Format::R8_UNORM),
            );
            let half_vis = self.add_apply(
                graph,
                ao,
                half_vis,
                "cacao_apply_r8",
                shape.layer_step,
                (aw, ah),
                queue,
            )?;
            let module = apply_module.replace("apply", "upsample");
            self.add_upsample(graph, inputs, half_vis, layers, &module, (w, h), queue)?
        };
        Ok((
            out,
            CacaoImages {
                layers,
                ao,
                importance,
                taps,
            },
        ))
    }

    /// De-interleave node: hardware depth into `layers` (R16F, 4 layers,
    /// half size). `layer_step` 3 writes only layers 0 and 3.
    pub fn add_prepare(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        layers: ImageHandle,
        layer_step: u32,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        self.add_prepare_strided(graph, inputs, layers, layer_step, 1, queue)
    }

    /// De-interleave of every `stride`-th pixel (2: the half-resolution mode).
    pub fn add_prepare_strided(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        layers: ImageHandle,
        layer_step: u32,
        stride: u32,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let d = graph.image_desc(inputs.depth).ok_or(Error::InvalidInput {
            what: "depth image",
            problem: "not an image of this graph".into(),
        })?;
        let (w, h) = (d.extent.width, d.extent.height);
        let pipe = self.pipelines.get("cacao_prepare", &SpecConstants::new())?;
        let cam = inputs.camera;
        let [rz, rw] = cam.linearize_rows();
        let mut push: Vec<u8> = rz
            .to_array()
            .iter()
            .chain(rw.to_array().iter())
            .chain(
                [
                    1.0 / w as f32,
                    1.0 / h as f32,
                    cam.forward_sign(),
                    cam.sky_depth(),
                ]
                .iter(),
            )
            .flat_map(|f| f.to_le_bytes())
            .collect();
        push.extend_from_slice(&(layer_step as i32).to_le_bytes());
        push.extend_from_slice(&(stride as i32).to_le_bytes());
        push.resize(pipe.reflection().push_constant_size as usize, 0);
        let depth = inputs.depth;
        let count = 4u32.div_ceil(layer_step);
        let mut p = graph.add_pass("cacao prepare depth", queue);
        p.read(depth, Access::ComputeSampledRead);
        let layers = write_layers(&mut p, layers, layer_step, Subresources::mip(0));
        p.record(move |ctx| {
            let groups = pipe.groups_for(half(w.div_ceil(stride)), half(h.div_ceil(stride)), 1);
            ctx.dispatch(
                &pipe,
                &[
                    Binding::sampled(0, depth),
                    Binding::storage_range(1, layers, Subresources::mip(0)),
                ],
                &push,
                [groups[0], groups[1], count],
            )
        });
        Ok(layers)
    }

    /// Depth MIP nodes, one pass per level.
    pub fn add_mips(
        &self,
        graph: &mut FrameGraph<'_>,
        mut layers: ImageHandle,
        shape: CacaoShape,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let desc = graph.image_desc(layers).ok_or(Error::InvalidInput {
            what: "layers",
            problem: "not an image of this graph".into(),
        })?;
        for m in 1..desc.mip_levels {
            let pipe = self.pipelines.get("cacao_mip", &SpecConstants::new())?;
            let e = desc.mip_extent(m);
            let push = (shape.layer_step as i32).to_le_bytes().to_vec();
            let count = 4u32.div_ceil(shape.layer_step);
            let src = layers;
            let mut p = graph.add_pass(&format!("cacao depth mip {m}"), queue);
            read_layers(
                &mut p,
                src,
                shape.layer_step,
                Subresources::mip(m - 1),
                Access::ComputeSampledRead,
            );
            let dst = write_layers(&mut p, src, shape.layer_step, Subresources::mip(m));
            p.record(move |ctx| {
                let groups = pipe.groups_for(e.width, e.height, 1);
                ctx.dispatch(
                    &pipe,
                    &[
                        Binding::sampled_range(0, src, Subresources::mip(m - 1)),
                        Binding::storage_range(1, dst, Subresources::mip(m)),
                    ],
                    &push,
                    [groups[0], groups[1], count],
                )
            });
            layers = dst;
        }
        Ok(layers)
    }

    fn ssao_push(inputs: &AoInputs, s: &CacaoSettings, w: u32, h: u32) -> Vec<u8> {
        let cam = &inputs.camera;
        let [px, py, pzw] = cam.shader_coefficients();
        let m = cam.normal_matrix().transpose();
        let v: Vec<f32> = [
            [px[0], px[1], px[2], 1.0 / w as f32],
            [py[0], py[1], py[2], 1.0 / h as f32],
            pzw,
            [m.x_axis.x, m.x_axis.y, m.x_axis.z, s.radius],
            [
                m.y_axis.x,
                m.y_axis.y,
                m.y_axis.z,
                s.horizon_angle_threshold,
            ],
            [m.z_axis.x, m.z_axis.y, m.z_axis.z, s.shadow_strength()],
            [
                s.shadow_power,
                s.shadow_clamp,
                s.fade_out_from,
                s.fade_out_to,
            ],
            [
                s.detail_shadow_strength,
                cam.sky_depth(),
                cam.forward_sign(),
                s.adaptive_quality_limit,
            ],
        ]
        .concat();
        v.iter().flat_map(|f| f.to_le_bytes()).collect()
    }

    fn ssao_spec(inputs: &AoInputs, s: &CacaoSettings, normal_mode: i32) -> SpecConstants {
        let shape = s.quality.shape();
        SpecConstants::new()
            .i32(0, shape.tap_pairs as i32)
            .i32(1, normal_mode)
            .i32(2, shape.mips as i32)
            .i32(3, shape.layer_step as i32)
            .bool(
                4,
                inputs
                    .normals
                    .is_some_and(|n| n.space == NormalSpace::World),
            )
            .bool(5, inputs.camera.is_orthographic())
            .i32(6, s.stride() as i32)
    }

    /// Base SSAO node over every computed layer.
    pub fn add_ssao(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &CacaoSettings,
        layers: ImageHandle,
        ao: ImageHandle,
    ) -> Result<ImageHandle> {
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let shape = settings.quality.shape();
        let normal_mode = checked
            .normal_encoding
            .map(|e| e.shader_mode())
            .unwrap_or(settings.normal_quality.shader_mode());
        let module = if inputs.normals.is_some() {
            "cacao_ssao_normals"
        } else {
            "cacao_ssao"
        };
        let stride = settings.stride();
        let pipe = self
            .pipelines
            .get(module, &Self::ssao_spec(inputs, settings, normal_mode))?;
        let push = Self::ssao_push(inputs, settings, w, h);
        let (depth, normals) = (inputs.depth, inputs.normals.map(|n| n.image));
        let count = 4u32.div_ceil(shape.layer_step);
        let mut p = graph.add_pass("cacao ssao", inputs.queue);
        read_layers(
            &mut p,
            layers,
            shape.layer_step,
            Subresources::ALL,
            Access::ComputeSampledRead,
        );
        p.read(depth, Access::ComputeSampledRead);
        if let Some(n) = normals {
            p.read(n, Access::ComputeSampledRead);
        }
        let ao = write_layers(&mut p, ao, shape.layer_step, Subresources::ALL);
        p.record(move |ctx| {
            let mut b = vec![
                Binding::sampled(0, layers),
                Binding::sampled(1, depth),
                Binding::storage_range(3, ao, Subresources::ALL),
            ];
            if let Some(n) = normals {
                b.push(Binding::sampled(2, n));
            }
            let groups = pipe.groups_for(half(w.div_ceil(stride)), half(h.div_ceil(stride)), 1);
            ctx.dispatch(&pipe, &b, &push, [groups[0], groups[1], count])
        });
        Ok(ao)
    }

    /// Importance map node and its two blurs; returns (importance, load counter).
    pub fn add_importance(
        &self,
        graph: &mut FrameGraph<'_>,
        ao: ImageHandle,
        layer_step: u32,
        full: (u32, u32),
        queue: QueueClass,
    ) -> Result<(ImageHandle, crate::graph::BufferHandle)> {
        self.add_importance_sized(
            graph,
            ao,
            layer_step,
            (full.0.div_ceil(8), full.1.div_ceil(8)),
            queue,
        )
    }

    /// The importance nodes for a map of `(iw, ih)` texels, each covering
    /// 4×4 texels of every computed layer of `ao` (a one-layer image works:
    /// GTAO's adaptive preset uses 4×4 pixel blocks of its base pass).
    pub fn add_importance_sized(
        &self,
        graph: &mut FrameGraph<'_>,
        ao: ImageHandle,
        layer_step: u32,
        (iw, ih): (u32, u32),
        queue: QueueClass,
    ) -> Result<(ImageHandle, crate::graph::BufferHandle)> {
        let map = self.pipelines.get(
            "cacao_importance",
            &SpecConstants::new().i32(0, layer_step as i32),
        )?;
        let blur_a = self
            .pipelines
            .get("cacao_importance_a", &SpecConstants::new())?;
        let blur_b = self
            .pipelines
            .get("cacao_importance_b", &SpecConstants::new())?;
        let imp = graph.create_image(
            "cacao importance",
            ImageDesc::new_2d(iw, ih, vk::Format::R8_UNORM),
        );
        let imp_a = graph.create_image(
            "cacao importance a",
            ImageDesc::new_2d(iw, ih, vk::Format::R8_UNORM),
        );
        let counter = graph.create_buffer("cacao load counter", BufferDesc { size: 4 });

        let mut p = graph.add_pass("cacao importance map", queue);
        read_layers(
            &mut p,
            ao,
            layer_step,
            Subresources::ALL,
            Access::ComputeSampledRead,
        );
        let imp = p.write(imp, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &map,
                &[Binding::sampled(0, ao), Binding::storage(1, imp)],
                &[],
                map.groups_for(iw, ih, 1),
            )
        });

        let mut p = graph.add_pass("cacao importance blur a", queue);
        p.read(imp, Access::ComputeSampledRead);
        let imp_a = p.write(imp_a, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &blur_a,
                &[Binding::sampled(0, imp), Binding::storage(1, imp_a)],
                &[],
                blur_a.groups_for(iw, ih, 1),
            )
        });

        let mut p = graph.add_pass("cacao load counter reset", queue);
        let counter = p.write_buffer(counter, Access::TransferDst);
        p.record(move |ctx| {
            let b = ctx.buffer(counter)?;
            unsafe {
                ctx.device()
                    .cmd_fill_buffer(ctx.command_buffer(), b, 0, 4, 0)
            };
            Ok(())
        });

        let mut p = graph.add_pass("cacao importance blur b", queue);
        p.read(imp_a, Access::ComputeSampledRead);
        let imp_b = p.write(imp, Access::ComputeStorageWrite);
        let counter = p.write_buffer(counter, Access::ComputeStorageReadWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &blur_b,
                &[
                    Binding::sampled(0, imp_a),
                    Binding::storage(1, imp_b),
                    Binding::StorageBuffer {
                        binding: 2,
                        buffer: counter,
                    },
                ],
                &[],
                blur_b.groups_for(iw, ih, 1),
            )
        });
        Ok((imp_b, counter))
    }

    /// Adaptive node: writes the refined occlusion into `out`.
    #[allow(clippy::too_many_arguments)]
    pub fn add_adaptive(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &CacaoSettings,
        layers: ImageHandle,
        base: ImageHandle,
        importance: (ImageHandle, crate::graph::BufferHandle),
        out: ImageHandle,
        taps: Option<ImageHandle>,
    ) -> Result<(ImageHandle, Option<ImageHandle>)> {
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let shape = settings.quality.shape();
        let normal_mode = checked
            .normal_encoding
            .map(|e| e.shader_mode())
            .unwrap_or(settings.normal_quality.shader_mode());
        let module = match (inputs.normals.is_some(), taps.is_some()) {
            (false, false) => "cacao_adaptive",
            (true, false) => "cacao_adaptive_normals",
            (false, true) => "cacao_adaptive_debug",
            (true, true) => {
                return Err(Error::InvalidInput {
                    what: "CACAO debug taps",
                    problem: "the taps view is available with normals rebuilt from depth only"
                        .into(),
                })
            }
        };
        let stride = settings.stride();
        let pipe = self
            .pipelines
            .get(module, &Self::ssao_spec(inputs, settings, normal_mode))?;
        let push = Self::ssao_push(inputs, settings, w, h);
        let (depth, normals) = (inputs.depth, inputs.normals.map(|n| n.image));
        let (imp, counter) = importance;
        let count = 4u32.div_ceil(shape.layer_step);
        let mut p = graph.add_pass("cacao adaptive", inputs.queue);
        read_layers(
            &mut p,
            layers,
            shape.layer_step,
            Subresources::ALL,
            Access::ComputeSampledRead,
        );
        read_layers(
            &mut p,
            base,
            shape.layer_step,
            Subresources::ALL,
            Access::ComputeSampledRead,
        );
        p.read(depth, Access::ComputeSampledRead)
            .read(imp, Access::ComputeSampledRead)
            .read_buffer(counter, Access::ComputeStorageRead);
        if let Some(n) = normals {
            p.read(n, Access::ComputeSampledRead);
        }
        let out = write_layers(&mut p, out, shape.layer_step, Subresources::ALL);
        let taps = taps.map(|t| write_layers(&mut p, t, shape.layer_step, Subresources::ALL));
        p.record(move |ctx| {
            let mut b = vec![
                Binding::sampled(0, layers),
                Binding::sampled(1, depth),
                Binding::storage_range(3, out, Subresources::ALL),
                Binding::sampled(4, imp),
                Binding::StorageBuffer {
                    binding: 5,
                    buffer: counter,
                },
                Binding::sampled(6, base),
            ];
            if let Some(n) = normals {
                b.push(Binding::sampled(2, n));
            }
            if let Some(t) = taps {
                b.push(Binding::storage_range(7, t, Subresources::ALL));
            }
            let groups = pipe.groups_for(half(w.div_ceil(stride)), half(h.div_ceil(stride)), 1);
            ctx.dispatch(&pipe, &b, &push, [groups[0], groups[1], count])
        });
        Ok((out, taps))
    }

    /// One edge-aware blur pass over every computed layer.
    #[allow(clippy::too_many_arguments)]
    pub fn add_blur(
        &self,
        graph: &mut FrameGraph<'_>,
        src: ImageHandle,
        dst: ImageHandle,
        sharpness: f32,
        layer_step: u32,
        queue: QueueClass,
        index: u32,
    ) -> Result<ImageHandle> {
        let d = graph.image_desc(src).ok_or(Error::InvalidInput {
            what: "AO layers",
            problem: "not an image of this graph".into(),
        })?;
        let pipe = self.pipelines.get(
            "cacao_blur",
            &SpecConstants::new().i32(0, layer_step as i32),
        )?;
        let push = sharpness.to_le_bytes().to_vec();
        let count = 4u32.div_ceil(layer_step);
        let mut p = graph.add_pass(&format!("cacao blur {}", index + 1), queue);
        read_layers(
            &mut p,
            src,
            layer_step,
            Subresources::ALL,
            Access::ComputeSampledRead,
        );
        let dst = write_layers(&mut p, dst, layer_step, Subresources::ALL);
        p.record(move |ctx| {
            let groups = pipe.groups_for(d.extent.width, d.extent.height, 1);
            ctx.dispatch(
                &pipe,
                &[
                    Binding::sampled(0, src),
                    Binding::storage_range(1, dst, Subresources::ALL),
                ],
                &push,
                [groups[0], groups[1], count],
            )
        });
        Ok(dst)
    }

    /// Apply node: re-interleave into the caller's output.
    #[allow(clippy::too_many_arguments)]
    pub fn add_apply(
        &self,
        graph: &mut FrameGraph<'_>,
        ao: ImageHandle,
        output: ImageHandle,
        module: &str,
        layer_step: u32,
        full: (u32, u32),
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let pipe = self
            .pipelines
            .get(module, &SpecConstants::new().i32(0, layer_step as i32))?;
        let mut p = graph.add_pass("cacao apply", queue);
        read_layers(
            &mut p,
            ao,
            layer_step,
            Subresources::ALL,
            Access::ComputeSampledRead,
        );
        let out = p.write(output, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &pipe,
                &[Binding::sampled(0, ao), Binding::storage(1, out)],
                &[],
                pipe.groups_for(full.0, full.1, 1),
            )
        });
        Ok(out)
    }

    /// Upsample node of the half-resolution mode: bilateral 5×5 from the
    /// half-resolution visibility to the full-resolution output.
    #[allow(clippy::too_many_arguments)]
    pub fn add_upsample(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        half_vis: ImageHandle,
        layers: ImageHandle,
        module: &str,
        full: (u32, u32),
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let pipe = self.pipelines.get(module, &SpecConstants::new())?;
        let cam = inputs.camera;
        let pzw = cam.shader_coefficients()[2];
        let mut push: Vec<u8> = pzw
            .iter()
            .chain([cam.sky_depth(), cam.forward_sign()].iter())
            .flat_map(|f| f.to_le_bytes())
            .collect();
        push.resize(pipe.reflection().push_constant_size as usize, 0);
        let depth = inputs.depth;
        let mut p = graph.add_pass("cacao upsample", queue);
        p.read(half_vis, Access::ComputeSampledRead)
            .read_range(layers, Access::ComputeSampledRead, Subresources::mip(0))
            .read(depth, Access::ComputeSampledRead);
        let out = p.write(inputs.output, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            let b = [
                Binding::sampled(0, half_vis),
                Binding::sampled_range(1, layers, Subresources::mip(0)),
                Binding::sampled(2, depth),
                Binding::storage(3, out),
            ];
            ctx.dispatch(&pipe, &b, &push, pipe.groups_for(full.0, full.1, 1))
        });
        Ok(out)
    }

    /// Re-interleaves a layered R16F image into `output` (R16F, full size)
    /// without filtering: the exact inverse of the de-interleave.
    pub fn add_interleave(
        &self,
        graph: &mut FrameGraph<'_>,
        layers: ImageHandle,
        output: ImageHandle,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        self.add_interleave_module(graph, layers, output, "cacao_interleave", queue)
    }

    /// Re-interleave with `module`: `cacao_interleave` (R16F) or
    /// `cacao_interleave_r8` (R8 layers, e.g. HBAO's cache-aware variant).
    pub fn add_interleave_module(
        &self,
        graph: &mut FrameGraph<'_>,
        layers: ImageHandle,
        output: ImageHandle,
        module: &str,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let d = graph.image_desc(output).ok_or(Error::InvalidInput {
            what: "output",
            problem: "not an image of this graph".into(),
        })?;
        let pipe = self.pipelines.get(module, &SpecConstants::new())?;
        let mut p = graph.add_pass("cacao interleave", queue);
        p.read_range(layers, Access::ComputeSampledRead, Subresources::mip(0));
        let out = p.write(output, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &pipe,
                &[
                    Binding::sampled_range(0, layers, Subresources::mip(0)),
                    Binding::storage(1, out),
                ],
                &[],
                pipe.groups_for(d.extent.width, d.extent.height, 1),
            )
        });
        Ok(out)
    }
}

/// Declares a read of every layer, even when the lowest preset computes only
/// layers 0 and 3: the descriptor's view spans all four, and Vulkan requires
/// the whole view to be in the declared layout. Layers 1 and 2 keep their
/// contents (only their layout changes).
fn read_layers(
    p: &mut crate::graph::PassBuilder<'_, '_>,
    image: ImageHandle,
    _layer_step: u32,
    range: Subresources,
    access: Access,
) {
    p.read_range(image, access, range);
}

/// Declares a write of every layer (see `read_layers`).
fn write_layers(
    p: &mut crate::graph::PassBuilder<'_, '_>,
    image: ImageHandle,
    _layer_step: u32,
    range: Subresources,
) -> ImageHandle {
    p.write_range(image, Access::ComputeStorageWrite, range)
}
