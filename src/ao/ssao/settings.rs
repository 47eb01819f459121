//! URP's SSAO presets and settings.

use crate::ao::technique::parse_value;
use crate::ao::{Blur, NoiseKind, NormalQuality};
use crate::error::{Error, Result};

/// URP's three quality levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SsaoQuality {
    /// 4 samples, derivative normals, Kawase blur.
    Low,
    /// 8 samples, 3-tap normals, Gaussian blur.
    Medium,
    /// 12 samples, 5-tap normals, bilateral blur.
    High,
}

impl std::str::FromStr for SsaoQuality {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        crate::ao::parse_named(s, &SsaoQuality::ALL, SsaoQuality::name, "SSAO quality")
    }
}

impl SsaoQuality {
    /// Every preset.
    pub const ALL: [SsaoQuality; 3] = [SsaoQuality::Low, SsaoQuality::Medium, SsaoQuality::High];
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            SsaoQuality::Low => "low",
            SsaoQuality::Medium => "medium",
            SsaoQuality::High => "high",
        }
    }
}

/// Every SSAO setting, with its default.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SsaoSettings {
    /// Samples per pixel (presets 4 / 8 / 12; 1 to 32 accepted).
    pub samples: u32,
    /// Sampling radius in view-space units. Default 0.3 (URP ships 0.035 for
    /// its own unit scale; vkao's scenes are metre-sized).
    pub radius: f32,
    /// Multiplier of the estimator. Default 1.0, tuned against ray-traced
    /// ground truth (URP ships 3.0, which doubles the error on vkao's scenes).
    pub intensity: f32,
    /// Linear depth beyond which there is no AO; it fades out quadratically
    /// towards it. Default 100 (URP).
    pub falloff_distance: f32,
    /// Power applied to the AO (URP's contrast constant). Default 1.5, tuned
    /// with the intensity (URP uses 0.6).
    pub contrast: f32,
    /// How much AO an engine should apply to direct lighting (URP's "direct
    /// lighting strength"); vkao passes it through. Default 0.25.
    pub direct_lighting_strength: f32,
    /// Noise rotating the samples. Default blue noise.
    pub noise: NoiseKind,
    /// Normal reconstruction when no normal buffer is given. Default medium.
    pub normal_quality: NormalQuality,
    /// Blur after the AO pass. Default by preset.
    pub blur: Blur,
    /// Compute the AO at half the width and height, then upsample it to the
    /// output guided by depth (an engine normal buffer is read at every
    /// other texel). Default false.
    pub half_resolution: bool,
}

impl Default for SsaoSettings {
    fn default() -> Self {
        Self::preset(SsaoQuality::Medium)
    }
}

impl SsaoSettings {
    /// The URP preset: samples, normal quality and blur by quality.
    pub fn preset(quality: SsaoQuality) -> Self {
        let (samples, normal_quality, blur) = match quality {
            SsaoQuality::Low => (4, NormalQuality::Low, Blur::Kawase),
            SsaoQuality::Medium => (8, NormalQuality::Medium, Blur::Gaussian),
            SsaoQuality::High => (12, NormalQuality::High, Blur::Bilateral),
        };
        Self {
            samples,
            radius: 0.3,
            intensity: 1.0,
            falloff_distance: 100.0,
            contrast: 1.5,
            direct_lighting_strength: 0.25,
            noise: NoiseKind::Blue,
            normal_quality,
            blur,
            half_resolution: false,
        }
    }

    /// Checks every value, naming the first bad one and what is accepted.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &'static str, problem: String| Err(Error::InvalidInput { what, problem });
        if !(1..=32).contains(&self.samples) {
            return bad(
                "SSAO samples",
                format!("{} is outside 1..=32", self.samples),
            );
        }
        for (what, v) in [
            ("SSAO radius", self.radius),
            ("SSAO intensity", self.intensity),
            ("SSAO falloff distance", self.falloff_distance),
            ("SSAO contrast", self.contrast),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return bad(what, format!("{v} must be a finite number above zero"));
            }
        }
        if !self.direct_lighting_strength.is_finite()
            || !(0.0..=1.0).contains(&self.direct_lighting_strength)
        {
            return bad(
                "SSAO direct lighting strength",
                format!("{} must be in [0, 1]", self.direct_lighting_strength),
            );
        }
        Ok(())
    }
}

impl crate::ao::technique::TechniqueSettings for SsaoSettings {
    fn parameters(&self) -> &'static [&'static str] {
        &[
            "radius",
            "samples",
            "intensity",
            "contrast",
            "blur",
            "half_resolution",
            "normal_quality",
        ]
    }
    fn set(&mut self, name: &str, value: &str) -> Result<bool> {
        match name {
            "radius" => self.radius = parse_value(name, value)?,
            "samples" => self.samples = parse_value(name, value)?,
            "intensity" => self.intensity = parse_value(name, value)?,
            "contrast" => self.contrast = parse_value(name, value)?,
            "blur" => self.blur = value.parse::<crate::ao::Blur>()?,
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
        SsaoSettings::validate(self)
    }
}
