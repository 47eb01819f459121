//! The one table of techniques and presets, and the object that owns every
//! technique's pipelines. Tools and tests read this table; nothing outside
//! `ao` names a technique in code.

use super::{
    AoInputs, Blur, Cacao, CacaoQuality, CacaoSettings, Falloff, Gtao, GtaoMode, GtaoQuality,
    GtaoSettings, Hbao, HbaoQuality, HbaoSettings, Ssao, SsaoQuality, SsaoSettings,
};
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::graph::{FrameGraph, ImageHandle};
use std::sync::OnceLock;

/// One of the four techniques.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Technique {
    /// Unity URP-style SSAO.
    Ssao,
    /// Horizon-based AO (Bavoil and Sainz).
    Hbao,
    /// Ground-truth AO (Jimenez et al., XeGTAO's form).
    Gtao,
    /// AMD FidelityFX CACAO.
    Cacao,
}

impl Technique {
    /// Every technique, in the order tools list them.
    pub const ALL: [Technique; 4] = [
        Technique::Ssao,
        Technique::Hbao,
        Technique::Gtao,
        Technique::Cacao,
    ];

    /// Lower-case name, as in a `technique:preset` spec.
    pub fn name(self) -> &'static str {
        match self {
            Technique::Ssao => "ssao",
            Technique::Hbao => "hbao",
            Technique::Gtao => "gtao",
            Technique::Cacao => "cacao",
        }
    }

    /// The technique's presets, lowest cost first.
    pub fn presets(self) -> impl Iterator<Item = Preset> {
        Preset::ALL
            .iter()
            .copied()
            .filter(move |p| p.technique == self)
    }

    /// The settings of its default preset.
    pub fn default_settings(self) -> AoSettings {
        self.default_preset().settings()
    }

    /// The preset a spec without `:preset` means, and the one tools show
    /// when they show one per technique.
    pub fn default_preset(self) -> Preset {
        let name = match self {
            Technique::Ssao => "medium",
            Technique::Hbao => "8dir",
            Technique::Gtao | Technique::Cacao => "high",
        };
        self.presets()
            .find(|p| p.name == name)
            .unwrap_or(Preset::ALL[0])
    }
}

impl std::fmt::Display for Technique {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Technique {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        super::parse_named(s, &Technique::ALL, Technique::name, "technique")
    }
}

/// A named starting point: a technique and one of its presets, written
/// `technique:preset` (`gtao:high`, `hbao:8dir`, `cacao:highest`).
#[derive(Clone, Copy)]
pub struct Preset {
    technique: Technique,
    name: &'static str,
    make: fn() -> AoSettings,
}

impl PartialEq for Preset {
    fn eq(&self, other: &Self) -> bool {
        (self.technique, self.name) == (other.technique, other.name)
    }
}
impl Eq for Preset {}

impl std::fmt::Debug for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Preset({self})")
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.technique.name(), self.name)
    }
}

const fn preset(technique: Technique, name: &'static str, make: fn() -> AoSettings) -> Preset {
    Preset {
        technique,
        name,
        make,
    }
}

fn gtao_mode(quality: GtaoQuality, mode: GtaoMode) -> AoSettings {
    let mut s = GtaoSettings::preset(quality);
    s.mode = mode;
    AoSettings::Gtao(s)
}

fn hbao_layered(quality: HbaoQuality) -> AoSettings {
    let mut s = HbaoSettings::preset(quality);
    s.deinterleaved = true;
    AoSettings::Hbao(s)
}

impl Preset {
    /// Every preset of every technique: the table tools and tests iterate.
    pub const ALL: &'static [Preset] = &[
        preset(Technique::Ssao, "low", || {
            AoSettings::Ssao(SsaoSettings::preset(SsaoQuality::Low))
        }),
        preset(Technique::Ssao, "medium", || {
            AoSettings::Ssao(SsaoSettings::preset(SsaoQuality::Medium))
        }),
        preset(Technique::Ssao, "high", || {
            AoSettings::Ssao(SsaoSettings::preset(SsaoQuality::High))
        }),
        preset(Technique::Hbao, "4dir", || {
            AoSettings::Hbao(HbaoSettings::preset(HbaoQuality::FourDirections))
        }),
        preset(Technique::Hbao, "8dir", || {
            AoSettings::Hbao(HbaoSettings::preset(HbaoQuality::EightDirections))
        }),
        preset(Technique::Hbao, "4dir-deinterleaved", || {
            hbao_layered(HbaoQuality::FourDirections)
        }),
        preset(Technique::Hbao, "8dir-deinterleaved", || {
            hbao_layered(HbaoQuality::EightDirections)
        }),
        preset(Technique::Gtao, "low", || {
            gtao_mode(GtaoQuality::Low, GtaoMode::Spatial)
        }),
        preset(Technique::Gtao, "medium", || {
            gtao_mode(GtaoQuality::Medium, GtaoMode::Spatial)
        }),
        preset(Technique::Gtao, "high", || {
            gtao_mode(GtaoQuality::High, GtaoMode::Spatial)
        }),
        preset(Technique::Gtao, "ultra", || {
            gtao_mode(GtaoQuality::Ultra, GtaoMode::Spatial)
        }),
        // Up to ultra's slices where CACAO's importance map asks for them.
        preset(Technique::Gtao, "adaptive", || {
            gtao_mode(GtaoQuality::Ultra, GtaoMode::Adaptive)
        }),
        preset(Technique::Gtao, "temporal", || {
            gtao_mode(GtaoQuality::High, GtaoMode::Temporal)
        }),
        preset(Technique::Cacao, "lowest", || {
            AoSettings::Cacao(CacaoSettings::preset(CacaoQuality::Lowest))
        }),
        preset(Technique::Cacao, "low", || {
            AoSettings::Cacao(CacaoSettings::preset(CacaoQuality::Low))
        }),
        preset(Technique::Cacao, "medium", || {
            AoSettings::Cacao(CacaoSettings::preset(CacaoQuality::Medium))
        }),
        preset(Technique::Cacao, "high", || {
            AoSettings::Cacao(CacaoSettings::preset(CacaoQuality::High))
        }),
        preset(Technique::Cacao, "highest", || {
            AoSettings::Cacao(CacaoSettings::preset(CacaoQuality::Highest))
        }),
    ];

    /// The technique.
    pub fn technique(self) -> Technique {
        self.technique
    }

    /// The preset's own name (`high`, `8dir`).
    pub fn name(self) -> &'static str {
        self.name
    }

    /// The preset's settings, to use as they are or to change.
    pub fn settings(self) -> AoSettings {
        (self.make)()
    }
}

impl std::str::FromStr for Preset {
    type Err = Error;
    /// `technique:preset`, or `technique` alone for its default preset.
    fn from_str(s: &str) -> Result<Self> {
        let (technique, name) = match s.split_once(':') {
            Some((t, p)) => (t.parse::<Technique>()?, Some(p)),
            None => (s.parse::<Technique>()?, None),
        };
        let Some(name) = name else {
            return Ok(technique.default_preset());
        };
        technique
            .presets()
            .find(|p| p.name == name)
            .ok_or_else(|| Error::InvalidInput {
                what: "preset",
                problem: format!(
                    "'{name}' is not a preset of {technique}; it has {}",
                    technique
                        .presets()
                        .map(|p| p.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    }
}

/// The settings of one AO evaluation: one technique's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AoSettings {
    /// SSAO.
    Ssao(SsaoSettings),
    /// HBAO.
    Hbao(HbaoSettings),
    /// GTAO.
    Gtao(GtaoSettings),
    /// CACAO.
    Cacao(CacaoSettings),
}

impl std::str::FromStr for AoSettings {
    type Err = Error;
    /// A preset's settings, from `technique:preset`.
    fn from_str(s: &str) -> Result<Self> {
        Ok(s.parse::<Preset>()?.settings())
    }
}

fn parse_value<T: std::str::FromStr>(name: &str, value: &str) -> Result<T> {
    value.parse().map_err(|_| Error::InvalidInput {
        what: "setting value",
        problem: format!("'{value}' is not a valid value for {name}"),
    })
}

impl AoSettings {
    /// Which technique these settings run.
    pub fn technique(&self) -> Technique {
        match self {
            AoSettings::Ssao(_) => Technique::Ssao,
            AoSettings::Hbao(_) => Technique::Hbao,
            AoSettings::Gtao(_) => Technique::Gtao,
            AoSettings::Cacao(_) => Technique::Cacao,
        }
    }

    /// Checks every value, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        match self {
            AoSettings::Ssao(s) => s.validate(),
            AoSettings::Hbao(s) => s.validate(),
            AoSettings::Gtao(s) => s.validate(),
            AoSettings::Cacao(s) => s.validate(),
        }
    }

    /// The world-space radius every technique has.
    pub fn radius(&self) -> f32 {
        match self {
            AoSettings::Ssao(s) => s.radius,
            AoSettings::Hbao(s) => s.radius,
            AoSettings::Gtao(s) => s.radius,
            AoSettings::Cacao(s) => s.radius,
        }
    }

    /// Calibrates the final contrast to `falloff`'s definition of AO where
    /// the technique has a calibration for it: GTAO's final power
    /// ([`GtaoSettings::calibrate_for`]); GTAO's presets as built are
    /// calibrated to [`Falloff::Hard`]. The other techniques have one
    /// tuning each, which this leaves as it is.
    pub fn calibrate_for(&mut self, falloff: Falloff) {
        if let AoSettings::Gtao(s) = self {
            s.calibrate_for(falloff);
        }
    }

    /// Whether the result builds up over frames (temporal GTAO), so one
    /// frame shows only part of it.
    pub fn is_temporal(&self) -> bool {
        matches!(self, AoSettings::Gtao(s) if s.mode == GtaoMode::Temporal)
    }

    /// Whether [`AoSettings::set`] takes `name` for this technique.
    pub fn has(&self, name: &str) -> bool {
        self.parameters().contains(&name)
    }

    /// Changes the world-space radius every technique has.
    pub fn set_radius(&mut self, radius: f32) {
        match self {
            AoSettings::Ssao(s) => s.radius = radius,
            AoSettings::Hbao(s) => s.radius = radius,
            AoSettings::Gtao(s) => s.radius = radius,
            AoSettings::Cacao(s) => s.radius = radius,
        }
    }

    /// The names [`AoSettings::set`] takes for this technique.
    pub fn parameters(&self) -> &'static [&'static str] {
        match self {
            AoSettings::Ssao(_) => &["radius", "samples", "intensity", "contrast", "blur"],
            AoSettings::Hbao(_) => &["radius", "steps", "strength", "deinterleaved"],
            AoSettings::Gtao(_) => &[
                "radius",
                "radius_multiplier",
                "falloff_range",
                "sample_distribution_power",
                "thin_occluder_compensation",
                "depth_mip_sampling_offset",
                "final_value_power",
                "denoise_passes",
                "mode",
            ],
            AoSettings::Cacao(_) => &[
                "radius",
                "shadow_multiplier",
                "shadow_power",
                "half_resolution",
            ],
        }
    }

    /// Sets one parameter by name (see [`AoSettings::parameters`]) from its
    /// text, as command lines and config files give it. A name the
    /// technique does not have is an error naming the ones it has.
    pub fn set(&mut self, name: &str, value: &str) -> Result<()> {
        let technique = self.technique();
        let parameters = self.parameters();
        match (self, name) {
            (AoSettings::Ssao(s), "radius") => s.radius = parse_value(name, value)?,
            (AoSettings::Hbao(s), "radius") => s.radius = parse_value(name, value)?,
            (AoSettings::Gtao(s), "radius") => s.radius = parse_value(name, value)?,
            (AoSettings::Cacao(s), "radius") => s.radius = parse_value(name, value)?,
            (AoSettings::Ssao(s), "samples") => s.samples = parse_value(name, value)?,
            (AoSettings::Ssao(s), "intensity") => s.intensity = parse_value(name, value)?,
            (AoSettings::Ssao(s), "contrast") => s.contrast = parse_value(name, value)?,
            (AoSettings::Ssao(s), "blur") => s.blur = value.parse::<Blur>()?,
            (AoSettings::Hbao(s), "steps") => s.steps = parse_value(name, value)?,
            (AoSettings::Hbao(s), "strength") => s.strength = parse_value(name, value)?,
            (AoSettings::Hbao(s), "deinterleaved") => s.deinterleaved = parse_value(name, value)?,
            (AoSettings::Gtao(s), "final_value_power") => {
                s.final_value_power = parse_value(name, value)?
            }
            (AoSettings::Gtao(s), "radius_multiplier") => {
                s.radius_multiplier = parse_value(name, value)?
            }
            (AoSettings::Gtao(s), "falloff_range") => s.falloff_range = parse_value(name, value)?,
            (AoSettings::Gtao(s), "sample_distribution_power") => {
                s.sample_distribution_power = parse_value(name, value)?
            }
            (AoSettings::Gtao(s), "thin_occluder_compensation") => {
                s.thin_occluder_compensation = parse_value(name, value)?
            }
            (AoSettings::Gtao(s), "depth_mip_sampling_offset") => {
                s.depth_mip_sampling_offset = parse_value(name, value)?
            }
            (AoSettings::Gtao(s), "mode") => {
                s.mode = match value {
                    "spatial" => GtaoMode::Spatial,
                    "adaptive" => GtaoMode::Adaptive,
                    "temporal" => GtaoMode::Temporal,
                    _ => {
                        return Err(Error::InvalidInput {
                            what: "GTAO mode",
                            problem: format!("'{value}' is not one of spatial, adaptive, temporal"),
                        })
                    }
                }
            }
            (AoSettings::Gtao(s), "denoise_passes") => s.denoise_passes = parse_value(name, value)?,
            (AoSettings::Cacao(s), "shadow_multiplier") => {
                s.shadow_multiplier = parse_value(name, value)?
            }
            (AoSettings::Cacao(s), "shadow_power") => s.shadow_power = parse_value(name, value)?,
            (AoSettings::Cacao(s), "half_resolution") => {
                s.half_resolution = parse_value(name, value)?
            }
            _ => {
                return Err(Error::InvalidInput {
                    what: "setting",
                    problem: format!(
                        "{technique} has no setting '{name}'; it has {}",
                        parameters.join(", ")
                    ),
                })
            }
        }
        Ok(())
    }
}

/// Every technique's pipelines, created on first use, behind one `add`.
/// Cheap to create; share one per device.
#[derive(Debug)]
pub struct Techniques {
    gpu: Gpu,
    ssao: OnceLock<Ssao>,
    hbao: OnceLock<Hbao>,
    gtao: OnceLock<Gtao>,
    cacao: OnceLock<Cacao>,
}

fn first_use<T>(cell: &OnceLock<T>, make: impl FnOnce() -> Result<T>) -> Result<&T> {
    if let Some(v) = cell.get() {
        return Ok(v);
    }
    // Two threads may both build a node here; one keeps it and the other's
    // is dropped, which costs time once and is never wrong.
    let made = make()?;
    Ok(cell.get_or_init(|| made))
}

impl Techniques {
    /// Nothing is created until a technique is first added.
    pub fn new(gpu: &Gpu) -> Self {
        Self {
            gpu: gpu.clone(),
            ssao: OnceLock::new(),
            hbao: OnceLock::new(),
            gtao: OnceLock::new(),
            cacao: OnceLock::new(),
        }
    }

    /// The SSAO node, for what only it offers (its noise texture).
    pub fn ssao(&self) -> Result<&Ssao> {
        first_use(&self.ssao, || Ssao::new(&self.gpu))
    }
    /// The HBAO node.
    pub fn hbao(&self) -> Result<&Hbao> {
        first_use(&self.hbao, || Hbao::new(&self.gpu))
    }
    /// The GTAO node, for what only it offers (temporal with motion
    /// vectors, bent normals).
    pub fn gtao(&self) -> Result<&Gtao> {
        first_use(&self.gtao, || Gtao::new(&self.gpu))
    }
    /// The CACAO node, for what only it offers (its debug images).
    pub fn cacao(&self) -> Result<&Cacao> {
        first_use(&self.cacao, || Cacao::new(&self.gpu))
    }

    /// Adds the technique `settings` choose, reading `inputs` and writing
    /// `inputs.output`; returns the output's new version.
    ///
    /// GTAO's adaptive mode rebuilds normals from depth (its module has no
    /// normal-buffer variant), so it ignores `inputs.normals`; its temporal
    /// mode assumes a still camera (use [`Gtao::add_temporal`] with motion
    /// vectors otherwise).
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &AoSettings,
    ) -> Result<ImageHandle> {
        match settings {
            AoSettings::Ssao(s) => self.ssao()?.add(graph, inputs, s),
            AoSettings::Hbao(s) => self.hbao()?.add(graph, inputs, s),
            AoSettings::Gtao(s) => self.gtao()?.add(graph, inputs, s),
            AoSettings::Cacao(s) => self.cacao()?.add(graph, inputs, s),
        }
    }
}
