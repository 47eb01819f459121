//! The one table of techniques and presets, and the object that owns every
//! technique's pipelines. Tools and tests read this table; nothing outside
//! `ao` names a technique in code.
//!
//! A technique is one row of [`technique_table!`] (below): its variant,
//! name, default preset, settings and node types, the [`Techniques`] field
//! that holds its node, and its presets. Everything a technique does beyond
//! that row lives in its own folder, through [`TechniqueSettings`].

use super::{
    AoInputs, Cacao, CacaoQuality, CacaoSettings, Falloff, Gtao, GtaoMode, GtaoQuality,
    GtaoSettings, Hbao, HbaoQuality, HbaoSettings, Ssao, SsaoQuality, SsaoSettings,
};
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::graph::{FrameGraph, ImageHandle};
use std::sync::OnceLock;

/// What the table asks of each technique's settings, implemented in the
/// technique's own folder, so the table needs no arm per setting.
pub(crate) trait TechniqueSettings {
    /// Checks every value, naming the first bad one.
    fn validate(&self) -> Result<()>;
    /// The world-space radius every technique has.
    fn radius_mut(&mut self) -> &mut f32;
    /// The names [`TechniqueSettings::set`] takes, `radius` first.
    fn parameters(&self) -> &'static [&'static str];
    /// Sets parameter `name` from its text; `Ok(false)` when the technique
    /// has no parameter of that name.
    fn set(&mut self, name: &str, value: &str) -> Result<bool>;
    /// See [`AoSettings::calibrate_for`]: most techniques have one tuning.
    fn calibrate_for(&mut self, _falloff: Falloff) {}
    /// See [`AoSettings::is_temporal`].
    fn is_temporal(&self) -> bool {
        false
    }
}

/// Parses one setting's value, naming the setting when it does not parse.
pub(crate) fn parse_value<T: std::str::FromStr>(name: &str, value: &str) -> Result<T> {
    value.parse().map_err(|_| Error::InvalidInput {
        what: "setting value",
        problem: format!("'{value}' is not a valid value for {name}"),
    })
}

/// The technique table. Each row makes a [`Technique`] variant, an
/// [`AoSettings`] variant, a [`Techniques`] accessor and the row's presets
/// in [`Preset::ALL`] (lowest cost first); every `match` over techniques is
/// generated from the rows, so a new technique is a new row.
macro_rules! technique_table {
    ($(
        $(#[$doc:meta])*
        $variant:ident {
            name: $name:literal,
            default_preset: $default:literal,
            settings: $settings:ty,
            node: $node:ty,
            field: $field:ident,
            presets: [$($preset:literal => $make:expr),+ $(,)?] $(,)?
        }
    )+) => {
        /// One of the techniques.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[non_exhaustive]
        pub enum Technique {
            $($(#[$doc])* $variant,)+
        }

        impl Technique {
            /// Every technique, in the order tools list them.
            pub const ALL: [Technique; [$($name),+].len()] = [$(Technique::$variant),+];

            /// Lower-case name, as in a `technique:preset` spec.
            pub fn name(self) -> &'static str {
                match self {
                    $(Technique::$variant => $name,)+
                }
            }

            /// The preset a spec without `:preset` means, and the one
            /// tools show when they show one per technique.
            pub fn default_preset(self) -> Preset {
                let name = match self {
                    $(Technique::$variant => $default,)+
                };
                self.presets()
                    .find(|p| p.name == name)
                    .unwrap_or(Preset::ALL[0])
            }
        }

        impl Preset {
            /// Every preset of every technique: the table tools and tests iterate.
            pub const ALL: &'static [Preset] = &[$($(
                preset(Technique::$variant, $preset, || AoSettings::$variant($make)),
            )+)+];
        }

        /// The settings of one AO evaluation: one technique's settings.
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[non_exhaustive]
        pub enum AoSettings {
            $($(#[$doc])* $variant($settings),)+
        }

        impl AoSettings {
            /// Which technique these settings run.
            pub fn technique(&self) -> Technique {
                match self {
                    $(AoSettings::$variant(_) => Technique::$variant,)+
                }
            }

            fn row(&self) -> &dyn TechniqueSettings {
                match self {
                    $(AoSettings::$variant(s) => s,)+
                }
            }

            fn row_mut(&mut self) -> &mut dyn TechniqueSettings {
                match self {
                    $(AoSettings::$variant(s) => s,)+
                }
            }
        }

        /// Every technique's pipelines, created on first use, behind one
        /// `add`. Cheap to create; share one per device.
        #[derive(Debug)]
        pub struct Techniques {
            gpu: Gpu,
            $($field: OnceLock<$node>,)+
        }

        impl Techniques {
            /// Nothing is created until a technique is first added.
            pub fn new(gpu: &Gpu) -> Self {
                Self {
                    gpu: gpu.clone(),
                    $($field: OnceLock::new(),)+
                }
            }

            $(
                #[doc = concat!("The ", $name, " node, built on first use, for what only it offers.")]
                pub fn $field(&self) -> Result<&$node> {
                    first_use(&self.$field, || <$node>::new(&self.gpu))
                }
            )+

            /// Adds the technique `settings` choose, reading `inputs` and
            /// writing `inputs.output`; returns the output's new version.
            /// Each technique's own `add` follows its settings' variant
            /// (GTAO's documents what its adaptive and temporal modes
            /// assume).
            pub fn add(
                &self,
                graph: &mut FrameGraph<'_>,
                inputs: &AoInputs,
                settings: &AoSettings,
            ) -> Result<ImageHandle> {
                match settings {
                    $(AoSettings::$variant(s) => self.$field()?.add(graph, inputs, s),)+
                }
            }
        }
    };
}

technique_table! {
    /// Unity URP-style SSAO.
    Ssao {
        name: "ssao",
        default_preset: "medium",
        settings: SsaoSettings,
        node: Ssao,
        field: ssao,
        presets: [
            "low" => SsaoSettings::preset(SsaoQuality::Low),
            "medium" => SsaoSettings::preset(SsaoQuality::Medium),
            "high" => SsaoSettings::preset(SsaoQuality::High),
            // Each technique's half-resolution preset: the AO of a quarter
            // of the pixels, upsampled by depth (HDRP's default, URP's
            // "Downsample").
            "medium-half" => SsaoSettings {
                half_resolution: true,
                ..SsaoSettings::preset(SsaoQuality::Medium)
            },
        ],
    }
    /// Horizon-based AO (Bavoil and Sainz).
    Hbao {
        name: "hbao",
        default_preset: "8dir",
        settings: HbaoSettings,
        node: Hbao,
        field: hbao,
        presets: [
            "4dir" => HbaoSettings::preset(HbaoQuality::FourDirections),
            "8dir" => HbaoSettings::preset(HbaoQuality::EightDirections),
            "4dir-deinterleaved" => HbaoSettings::deinterleaved(HbaoQuality::FourDirections),
            "8dir-deinterleaved" => HbaoSettings::deinterleaved(HbaoQuality::EightDirections),
            "4dir-half" => HbaoSettings {
                half_resolution: true,
                ..HbaoSettings::preset(HbaoQuality::FourDirections)
            },
        ],
    }
    /// Ground-truth AO (Jimenez et al., XeGTAO's form).
    Gtao {
        name: "gtao",
        default_preset: "high",
        settings: GtaoSettings,
        node: Gtao,
        field: gtao,
        presets: [
            "low" => GtaoSettings::preset(GtaoQuality::Low),
            "medium" => GtaoSettings::preset(GtaoQuality::Medium),
            "high" => GtaoSettings::preset(GtaoQuality::High),
            "ultra" => GtaoSettings::preset(GtaoQuality::Ultra),
            // Up to nine slices where CACAO's importance map asks for them.
            "adaptive" => GtaoSettings::in_mode(GtaoQuality::Ultra, GtaoMode::Adaptive),
            "temporal" => GtaoSettings::in_mode(GtaoQuality::High, GtaoMode::Temporal),
            "high-half" => GtaoSettings {
                half_resolution: true,
                ..GtaoSettings::preset(GtaoQuality::High)
            },
        ],
    }
    /// AMD FidelityFX CACAO.
    Cacao {
        name: "cacao",
        default_preset: "high",
        settings: CacaoSettings,
        node: Cacao,
        field: cacao,
        presets: [
            "lowest" => CacaoSettings::preset(CacaoQuality::Lowest),
            "low" => CacaoSettings::preset(CacaoQuality::Low),
            "medium" => CacaoSettings::preset(CacaoQuality::Medium),
            "high" => CacaoSettings::preset(CacaoQuality::High),
            "highest" => CacaoSettings::preset(CacaoQuality::Highest),
        ],
    }
}

impl Technique {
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

impl Preset {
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

impl std::str::FromStr for AoSettings {
    type Err = Error;
    /// A preset's settings, from `technique:preset`.
    fn from_str(s: &str) -> Result<Self> {
        Ok(s.parse::<Preset>()?.settings())
    }
}

impl AoSettings {
    /// Checks every value, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        self.row().validate()
    }

    /// The world-space radius every technique has.
    pub fn radius(&self) -> f32 {
        // Settings are small and `Copy`; one accessor serves both ways.
        let mut settings = *self;
        *settings.row_mut().radius_mut()
    }

    /// Changes the world-space radius every technique has.
    pub fn set_radius(&mut self, radius: f32) {
        *self.row_mut().radius_mut() = radius;
    }

    /// Calibrates the final contrast to `falloff`'s definition of AO where
    /// the technique has a calibration for it (GTAO's final power; its
    /// presets as built are calibrated to [`Falloff::Hard`]). The other
    /// techniques have one tuning each, which this leaves as it is.
    pub fn calibrate_for(&mut self, falloff: Falloff) {
        self.row_mut().calibrate_for(falloff);
    }

    /// Whether the result builds up over frames (temporal GTAO), so one
    /// frame shows only part of it.
    pub fn is_temporal(&self) -> bool {
        self.row().is_temporal()
    }

    /// Whether [`AoSettings::set`] takes `name` for this technique.
    pub fn has(&self, name: &str) -> bool {
        self.parameters().contains(&name)
    }

    /// The names [`AoSettings::set`] takes for this technique.
    pub fn parameters(&self) -> &'static [&'static str] {
        self.row().parameters()
    }

    /// Sets one parameter by name (see [`AoSettings::parameters`]) from its
    /// text, as command lines and config files give it. A name the
    /// technique does not have is an error naming the ones it has.
    pub fn set(&mut self, name: &str, value: &str) -> Result<()> {
        if self.row_mut().set(name, value)? {
            return Ok(());
        }
        Err(Error::InvalidInput {
            what: "setting",
            problem: format!(
                "{} has no setting '{name}'; it has {}",
                self.technique(),
                self.parameters().join(", ")
            ),
        })
    }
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
