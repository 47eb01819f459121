//! HBAO's presets and settings.

use crate::ao::technique::parse_value;
use crate::ao::NormalQuality;
use crate::error::{Error, Result};

/// HBAO's two presets: directions per pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum HbaoQuality {
    /// 4 directions.
    FourDirections,
    /// 8 directions.
    EightDirections,
}

impl HbaoQuality {
    /// Every preset.
    pub const ALL: [HbaoQuality; 2] = [HbaoQuality::FourDirections, HbaoQuality::EightDirections];
    /// Its name: `4dir` or `8dir`.
    pub fn name(self) -> &'static str {
        match self {
            HbaoQuality::FourDirections => "4dir",
            HbaoQuality::EightDirections => "8dir",
        }
    }
    /// Directions per pixel.
    pub fn directions(self) -> u32 {
        match self {
            HbaoQuality::FourDirections => 4,
            HbaoQuality::EightDirections => 8,
        }
    }
}

impl std::str::FromStr for HbaoQuality {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        crate::ao::parse_named(s, &HbaoQuality::ALL, HbaoQuality::name, "HBAO quality")
    }
}

/// Every HBAO setting, with its default.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct HbaoSettings {
    /// Directions per pixel, 4 or 8. Default 8.
    pub directions: u32,
    /// Steps per direction (1 to 16). Default 6.
    pub steps: u32,
    /// World-space radius R. Default 0.5.
    pub radius: f32,
    /// Angle bias in radians added to the tangent angle, against false
    /// occlusion on coarse tessellation. Default 0.17 (10°; the original's
    /// 30° predates tangents taken along the samples, which need less).
    pub angle_bias: f32,
    /// Multiplier of the AO. Default 1.0.
    pub strength: f32,
    /// Depth sharpness of the cross-bilateral blur (0: plain Gaussian). Default 8.
    pub blur_sharpness: f32,
    /// Normal reconstruction when no normal buffer is given. Default high.
    pub normal_quality: NormalQuality,
    /// Run inside four de-interleaved half-resolution layers (cache-aware,
    /// CACAO's layout) instead of at full resolution. Default off.
    pub deinterleaved: bool,
    /// Compute the AO at half the width and height, then upsample it to the
    /// output guided by depth (an engine normal buffer is read at every
    /// other texel). Default false.
    pub half_resolution: bool,
}

impl Default for HbaoSettings {
    fn default() -> Self {
        Self::preset(HbaoQuality::EightDirections)
    }
}

impl HbaoSettings {
    /// `quality`'s preset in the cache-aware de-interleaved variant.
    pub fn deinterleaved(quality: HbaoQuality) -> Self {
        Self {
            deinterleaved: true,
            ..Self::preset(quality)
        }
    }

    /// The 4- or 8-direction preset.
    pub fn preset(quality: HbaoQuality) -> Self {
        Self {
            directions: quality.directions(),
            steps: 6,
            radius: 0.5,
            angle_bias: 0.17,
            strength: 1.0,
            blur_sharpness: 8.0,
            normal_quality: NormalQuality::High,
            deinterleaved: false,
            half_resolution: false,
        }
    }

    /// Checks every value, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &'static str, problem: String| Err(Error::InvalidInput { what, problem });
        if self.directions != 4 && self.directions != 8 {
            return bad(
                "HBAO directions",
                format!("{} must be 4 or 8", self.directions),
            );
        }
        if !(1..=16).contains(&self.steps) {
            return bad("HBAO steps", format!("{} is outside 1..=16", self.steps));
        }
        for (what, v) in [
            ("HBAO radius", self.radius),
            ("HBAO strength", self.strength),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return bad(what, format!("{v} must be a finite number above zero"));
            }
        }
        if !self.angle_bias.is_finite() || !(0.0..1.5).contains(&self.angle_bias) {
            return bad(
                "HBAO angle bias",
                format!("{} must be in [0, 1.5) radians", self.angle_bias),
            );
        }
        if !self.blur_sharpness.is_finite() || self.blur_sharpness < 0.0 {
            return bad(
                "HBAO blur sharpness",
                format!("{} must be zero or more", self.blur_sharpness),
            );
        }
        Ok(())
    }
}

impl crate::ao::technique::TechniqueSettings for HbaoSettings {
    fn parameters(&self) -> &'static [&'static str] {
        &[
            "radius",
            "steps",
            "strength",
            "deinterleaved",
            "half_resolution",
            "normal_quality",
        ]
    }
    fn set(&mut self, name: &str, value: &str) -> Result<bool> {
        match name {
            "radius" => self.radius = parse_value(name, value)?,
            "steps" => self.steps = parse_value(name, value)?,
            "strength" => self.strength = parse_value(name, value)?,
            "deinterleaved" => self.deinterleaved = parse_value(name, value)?,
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
        HbaoSettings::validate(self)
    }
}
