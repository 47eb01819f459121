//! CACAO's presets and settings, FidelityFX's defaults.

use crate::ao::technique::parse_value;
use crate::ao::NormalQuality;
use crate::error::{Error, Result};

/// The importance threshold of the adaptive passes: FidelityFX CACAO's
/// default, which GTAO's adaptive variant shares.
pub(crate) const ADAPTIVE_QUALITY_LIMIT: f32 = 0.45;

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
        crate::ao::parse_named(s, &CacaoQuality::ALL, CacaoQuality::name, "CACAO quality")
    }
}

/// Every CACAO setting; the defaults are FidelityFX CACAO's.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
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
    /// The disc every pass samples, as the number of table taps that reach
    /// its edge: more taps (the adaptive pass's) sample the same disc more
    /// densely, so every count estimates the same value. Highest samples
    /// high's disc with medium's base count.
    pub disc_pairs: u32,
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
        let (tap_pairs, disc_pairs, mips, layer_step, adaptive) = match self {
            CacaoQuality::Lowest => (3, 3, 1, 3, false),
            CacaoQuality::Low => (3, 3, 1, 1, false),
            CacaoQuality::Medium => (5, 5, 4, 1, false),
            CacaoQuality::High => (12, 12, 4, 1, false),
            CacaoQuality::Highest => (5, 12, 4, 1, true),
        };
        CacaoShape {
            tap_pairs,
            disc_pairs,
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
            adaptive_quality_limit: ADAPTIVE_QUALITY_LIMIT,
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

impl crate::ao::technique::TechniqueSettings for CacaoSettings {
    fn parameters(&self) -> &'static [&'static str] {
        &[
            "radius",
            "shadow_multiplier",
            "shadow_power",
            "half_resolution",
            "normal_quality",
        ]
    }
    fn set(&mut self, name: &str, value: &str) -> Result<bool> {
        match name {
            "radius" => self.radius = parse_value(name, value)?,
            "shadow_multiplier" => self.shadow_multiplier = parse_value(name, value)?,
            "shadow_power" => self.shadow_power = parse_value(name, value)?,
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
        CacaoSettings::validate(self)
    }
}
