//! The command-line conventions every example follows, defined once: clap
//! derive for the flags, the argument types the examples share (image size,
//! scene, camera, technique selection, lanes, frame counts) with their
//! parsers and ranges, and one exit convention. `-h`/`--help` prints to
//! stdout and exits 0; a usage error is one line on stderr that names the
//! flag, `TOOL: PROBLEM; see --help`, and exits 2. Each example validates
//! everything before it writes anything, so a refused command line leaves
//! no folder or file behind.

// Each example uses a different part of this file.
#![allow(dead_code)]

use glam::Vec3;
use std::ops::RangeInclusive;
use vkao::ao::{Preset, Technique};
use vkao::graph::LaneMode;

/// Image sides every example accepts: lavapipe's and most GPUs' largest
/// 2D image extent.
pub const SIDE: RangeInclusive<u32> = 1..=16384;

/// Frame counts of the measuring tools: far more than any measurement
/// needs, and far from wrapping a u32.
pub const FRAMES: RangeInclusive<u32> = 1..=10_000;

// The convention itself (parsing, usage errors) is the library's, shared
// with vkao's own binaries.
#[allow(unused_imports)] // each example uses a different part
pub use vkao::cli::{parse, usage_error};

/// An image size, `WxH`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

impl Size {
    pub fn pair(self) -> (u32, u32) {
        (self.width, self.height)
    }
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

/// `--size WxH`, each side within [`SIDE`].
pub fn size(value: &str) -> Result<Size, String> {
    size_within(value, SIDE)
}

/// `WxH` with each side within `side`, for a tool whose sides are bounded
/// more tightly than [`SIDE`].
pub fn size_within(value: &str, side: RangeInclusive<u32>) -> Result<Size, String> {
    let problem = || {
        format!(
            "expected WxH, e.g. 1280x720, each side a whole number from {} to {}",
            side.start(),
            side.end()
        )
    };
    let (w, h) = value.split_once('x').ok_or_else(problem)?;
    let side = |s: &str| whole_in(s, side.clone()).map_err(|_| problem());
    Ok(Size {
        width: side(w)?,
        height: side(h)?,
    })
}

/// A whole number within `range`: parsing alone accepts 4294967295, which
/// later arithmetic wraps.
pub fn whole_in(value: &str, range: RangeInclusive<u32>) -> Result<u32, String> {
    value
        .trim()
        .parse::<u32>()
        .ok()
        .filter(|n| range.contains(n))
        .ok_or_else(|| {
            format!(
                "needs a whole number from {} to {}",
                range.start(),
                range.end()
            )
        })
}

/// A frame count within [`FRAMES`].
pub fn frames(value: &str) -> Result<u32, String> {
    whole_in(value, FRAMES)
}

/// A picture to write as PNG (the only format the tools' pictures are
/// encoded in), checked when the command line is read so a wrong name
/// fails before any frame is rendered instead of after all of them. (The
/// place itself is checked by the write rule when the run starts.)
pub fn png_path(value: &str) -> Result<std::path::PathBuf, String> {
    let path = std::path::PathBuf::from(value);
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(format!(
            "{value:?} does not end in .png; the picture is written as PNG"
        ));
    }
    Ok(path)
}

/// `x,y,z`, three finite numbers.
pub fn vec3(value: &str) -> Result<Vec3, String> {
    let parts: Vec<f32> = value
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| "expected three numbers x,y,z".to_owned())?;
    match parts[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        _ => Err("expected three finite numbers x,y,z".into()),
    }
}

/// A vertical field of view in degrees, strictly between 0 and 180.
pub fn fov_y(value: &str) -> Result<f32, String> {
    value
        .trim()
        .parse::<f32>()
        .ok()
        .filter(|f| f.is_finite() && *f > 0.0 && *f < 180.0)
        .ok_or_else(|| "expected degrees between 0 and 180 (exclusive)".into())
}

/// `--lanes auto|single|split`.
pub fn lanes(value: &str) -> Result<LaneMode, String> {
    value.parse().map_err(|e: vkao::Error| e.to_string())
}

/// The presets a tool runs, from the library's one table: `all`, a
/// technique (every preset of it), or `technique:preset`; several joined
/// by commas (`ssao:high,gtao`).
#[derive(Debug, Clone, PartialEq)]
pub struct Selection(pub Vec<Preset>);

impl Selection {
    /// The techniques selected, in the table's order.
    pub fn techniques(&self) -> Vec<Technique> {
        Technique::ALL
            .into_iter()
            .filter(|t| self.0.iter().any(|p| p.technique() == *t))
            .collect()
    }

    pub fn has(&self, technique: Technique) -> bool {
        self.0.iter().any(|p| p.technique() == technique)
    }

    /// Refuses `flag` unless every selected preset is of `technique`.
    pub fn only(&self, technique: Technique, flag: &str) -> Result<(), String> {
        match self.0.iter().find(|p| p.technique() != technique) {
            Some(other) => Err(format!(
                "{flag} applies to {technique} only, and the selection includes {other} (drop {flag}, or choose --technique {technique})"
            )),
            None => Ok(()),
        }
    }

    /// Refuses `flag` unless some selected preset is of `technique`.
    pub fn needs(&self, technique: Technique, flag: &str) -> Result<(), String> {
        if self.has(technique) {
            Ok(())
        } else {
            Err(format!(
                "{flag} applies to {technique}, which the selection does not include (drop {flag}, or add {technique} to --technique)"
            ))
        }
    }
}

/// Every technique and its presets, for help texts.
pub fn table() -> String {
    let list = Technique::ALL
        .iter()
        .map(|t| {
            let presets: Vec<&str> = t.presets().map(|p| p.name()).collect();
            format!("{t}: {}", presets.join(", "))
        })
        .collect::<Vec<_>>()
        .join("; ");
    format!("Techniques and their presets (technique:preset): {list}.")
}

/// `--technique` as a selection.
pub fn selection(value: &str) -> Result<Selection, String> {
    let mut presets: Vec<Preset> = Vec::new();
    for part in value.split(',').map(str::trim) {
        let chosen: Vec<Preset> = if part == "all" {
            Preset::ALL.to_vec()
        } else if part.contains(':') {
            vec![part.parse().map_err(|e: vkao::Error| e.to_string())?]
        } else {
            let t: Technique = part
                .parse()
                .map_err(|e: vkao::Error| format!("{e} (or all)"))?;
            t.presets().collect()
        };
        for p in chosen {
            if !presets.contains(&p) {
                presets.push(p);
            }
        }
    }
    Ok(Selection(presets))
}

/// `--technique` naming exactly one preset (`technique` alone: its
/// default preset), for tools that show one.
pub fn one_preset(value: &str) -> Result<Preset, String> {
    value.parse().map_err(|e: vkao::Error| e.to_string())
}

/// The scene: a built-in one or an OBJ file.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneArgs {
    /// A built-in scene (room, spheres) or the path of an OBJ file.
    #[arg(long, value_name = "NAME|PATH.obj", default_value = "room")]
    pub scene: String,
    /// Load the OBJ as it is, without recentring and rescaling it.
    #[arg(long)]
    pub mesh_as_is: bool,
}

impl SceneArgs {
    /// The scene these flags name.
    pub fn load(&self) -> vkao::Result<vkao::scene::Scene> {
        vkao::scene::load(
            &self.scene,
            vkao::scene::ObjOptions {
                as_is: self.mesh_as_is,
                ..Default::default()
            },
        )
    }

    /// Refuses `--mesh-as-is` with a built-in scene, which has no mesh to
    /// keep as it is (`vkao::scene::load` reads a name ending in .obj as a
    /// file; any other is a built-in scene).
    pub fn check(&self) -> Result<(), String> {
        let is_obj = self.scene.to_ascii_lowercase().ends_with(".obj");
        // A name that is no built-in scene is a wrong command line, said on
        // one line whatever it holds (`{:?}` shows a newline as `\n`).
        if !is_obj && !vkao::scene::BUILTIN.contains(&self.scene.as_str()) {
            return Err(format!(
                "--scene {:?} is neither a built-in scene ({}) nor a PATH.obj",
                self.scene,
                vkao::scene::BUILTIN.join(", ")
            ));
        }
        if self.mesh_as_is && !is_obj {
            return Err(format!(
                "--mesh-as-is applies to an OBJ file, and --scene '{}' is a built-in scene (drop --mesh-as-is, or pass --scene PATH.obj)",
                self.scene
            ));
        }
        Ok(())
    }
}

/// A camera placed by hand instead of the scene's own.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct CameraArgs {
    /// Camera position.
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_hyphen_values = true)]
    pub eye: Option<Vec3>,
    /// The point the camera looks at.
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_hyphen_values = true)]
    pub target: Option<Vec3>,
    /// Vertical field of view.
    #[arg(long, value_name = "DEGREES", value_parser = fov_y)]
    pub fov_y: Option<f32>,
}

/// Where the lanes run.
#[derive(clap::Args, Debug, Clone)]
pub struct LaneArgs {
    /// auto: async compute where the device has a second queue; single:
    /// one queue; split: two lanes even on one queue.
    #[arg(long, value_name = "auto|single|split", default_value = "auto", value_parser = lanes)]
    pub lanes: LaneMode,
}
