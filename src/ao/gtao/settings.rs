//! GTAO's presets and settings; XeGTAO's defaults unless noted.

use crate::ao::technique::parse_value;
use crate::ao::{Falloff, NoiseKind, NormalQuality};
use crate::error::{Error, Result};

/// XeGTAO's presets: slices × steps per side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GtaoQuality {
    /// 1 slice × 2 steps.
    Low,
    /// 2 × 2.
    Medium,
    /// 3 × 3.
    High,
    /// 5 × 3: as accurate as XeGTAO's 9 × 3 on every shared scene (within
    /// 0.05 dB) at about two thirds of its cost.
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
            GtaoQuality::Ultra => (5, 3),
            quality => quality.xegtao_slices_steps(),
        }
    }

    /// XeGTAO's (slices, steps per side) for this quality: the same but
    /// for ultra's 9 × 3, which the adaptive mode keeps as its most slices
    /// (five cost it up to 0.33 dB on the shared scenes).
    pub fn xegtao_slices_steps(self) -> (u32, u32) {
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
        crate::ao::parse_named(s, &GtaoQuality::ALL, GtaoQuality::name, "GTAO quality")
    }
}

/// How the slices of a frame are taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum GtaoMode {
    /// Every slice of the preset, every frame.
    #[default]
    Spatial,
    /// A one-slice base, then up to the preset's slices where CACAO's
    /// importance map asks (an experiment beyond XeGTAO; normals from depth).
    Adaptive,
    /// One slice a frame, accumulated over frames (a still camera unless
    /// [`Gtao::add_temporal`](super::Gtao::add_temporal) gets motion vectors).
    Temporal,
}

/// Every GTAO setting; defaults are XeGTAO's unless noted.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct GtaoSettings {
    /// Slices × steps preset.
    pub quality: GtaoQuality,
    /// Spatial, adaptive or temporal. Default spatial.
    pub mode: GtaoMode,
    /// World-space radius. Default 0.5.
    pub radius: f32,
    /// Scale of the radius the horizons are searched over: XeGTAO's
    /// `RadiusMultiplier`, which makes its falloff-weighted horizons match
    /// a ray-traced reference whose rays are `radius` long. Default 1.457
    /// (XeGTAO's).
    pub radius_multiplier: f32,
    /// Fraction of the radius over which samples fade out. Default 0.615.
    pub falloff_range: f32,
    /// Power distributing steps along a slice (more near the centre). Default 2.0.
    pub sample_distribution_power: f32,
    /// How much faster thin occluders (large depth difference) fade. Default 0.
    pub thin_occluder_compensation: f32,
    /// Power applied to the final visibility: the contrast that matches a
    /// definition of AO. Default 1.4, calibrated to the hard-cutoff
    /// definition (XeGTAO's default, 2.2, over-darkens once open ground is
    /// unbiased); see [`GtaoSettings::calibrate_for`].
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
    /// Compute the AO at half the width and height, then upsample it to the
    /// output guided by depth (an engine normal buffer is read at every
    /// other texel). Default false.
    pub half_resolution: bool,
}

impl GtaoSettings {
    /// (slices, steps per side) the horizon pass takes: the quality's; in
    /// the adaptive mode, the most a pixel gets (XeGTAO's count).
    pub fn slices_steps(&self) -> (u32, u32) {
        match self.mode {
            GtaoMode::Adaptive => self.quality.xegtao_slices_steps(),
            _ => self.quality.slices_steps(),
        }
    }

    /// `quality`'s preset in `mode`.
    pub fn in_mode(quality: GtaoQuality, mode: GtaoMode) -> Self {
        Self {
            mode,
            ..Self::preset(quality)
        }
    }

    /// The radius the horizons are searched over: `radius` scaled by
    /// `radius_multiplier`.
    pub fn effective_radius(&self) -> f32 {
        self.radius * self.radius_multiplier
    }

    /// The final power that matches `falloff`'s definition of AO, fitted
    /// with the quality tool over all eleven shared scenes (320x180, 64 spp,
    /// R = 0.5) and checked by leaving each scene out in turn (README, GTAO):
    /// 1.4 against the hard cutoff (XeGTAO's reference), 1.0
    /// against the quadratic falloff, which is lighter. The radius
    /// multiplier is the same for both.
    pub fn calibrated_final_power(falloff: Falloff) -> f32 {
        match falloff {
            Falloff::Hard => 1.4,
            Falloff::Quadratic => 1.0,
        }
    }

    /// Sets the final power to the one that matches `falloff`'s definition
    /// of AO, leaving everything else as it is.
    pub fn calibrate_for(&mut self, falloff: Falloff) {
        self.final_value_power = Self::calibrated_final_power(falloff);
    }

    /// A preset with the defaults.
    pub fn preset(quality: GtaoQuality) -> Self {
        Self {
            quality,
            mode: GtaoMode::Spatial,
            radius: 0.5,
            radius_multiplier: 1.457,
            falloff_range: 0.615,
            sample_distribution_power: 2.0,
            thin_occluder_compensation: 0.0,
            final_value_power: Self::calibrated_final_power(Falloff::Hard),
            depth_mip_sampling_offset: 3.3,
            denoise_passes: 1,
            denoise_blur_beta: 1.2,
            noise: NoiseKind::InterleavedGradient,
            normal_quality: NormalQuality::High,
            multi_bounce_albedo: None,
            half_resolution: false,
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
            ("GTAO radius multiplier", self.radius_multiplier),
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

impl crate::ao::technique::TechniqueSettings for GtaoSettings {
    fn parameters(&self) -> &'static [&'static str] {
        &[
            "radius",
            "radius_multiplier",
            "falloff_range",
            "sample_distribution_power",
            "thin_occluder_compensation",
            "depth_mip_sampling_offset",
            "final_value_power",
            "denoise_passes",
            "mode",
            "half_resolution",
            "normal_quality",
        ]
    }
    fn calibrate_for(&mut self, falloff: crate::ao::Falloff) {
        GtaoSettings::calibrate_for(self, falloff)
    }
    fn is_temporal(&self) -> bool {
        self.mode == GtaoMode::Temporal
    }
    fn set(&mut self, name: &str, value: &str) -> Result<bool> {
        match name {
            "radius" => self.radius = parse_value(name, value)?,
            "final_value_power" => self.final_value_power = parse_value(name, value)?,
            "radius_multiplier" => self.radius_multiplier = parse_value(name, value)?,
            "falloff_range" => self.falloff_range = parse_value(name, value)?,
            "sample_distribution_power" => {
                self.sample_distribution_power = parse_value(name, value)?
            }
            "thin_occluder_compensation" => {
                self.thin_occluder_compensation = parse_value(name, value)?
            }
            "depth_mip_sampling_offset" => {
                self.depth_mip_sampling_offset = parse_value(name, value)?
            }
            "mode" => self.mode = value.parse::<GtaoMode>()?,
            "denoise_passes" => self.denoise_passes = parse_value(name, value)?,
            "half_resolution" => self.half_resolution = parse_value(name, value)?,
            "normal_quality" => self.normal_quality = value.parse::<crate::ao::NormalQuality>()?,
            _ => return Ok(false),
        }
        Ok(true)
    }
    fn radius_mut(&mut self) -> &mut f32 {
        &mut self.radius
    }
    fn validate(&self) -> Result<()> {
        GtaoSettings::validate(self)
    }
}

impl std::str::FromStr for GtaoMode {
    type Err = Error;
    fn from_str(value: &str) -> Result<Self> {
        match value {
            "spatial" => Ok(GtaoMode::Spatial),
            "adaptive" => Ok(GtaoMode::Adaptive),
            "temporal" => Ok(GtaoMode::Temporal),
            _ => Err(Error::InvalidInput {
                what: "GTAO mode",
                problem: format!("'{value}' is not one of spatial, adaptive, temporal"),
            }),
        }
    }
}
