//! Wavefront OBJ loading. tobj parses and triangulates; this file first checks
//! what tobj trusts (index ranges, number sizes, finite coordinates) so a
//! hostile or broken file gives an error with a line number, never a panic.

use std::io::Cursor;
use std::path::Path;

use glam::{DVec3, Mat4, Vec3};

use super::mesh::{Mesh, Scene, SceneCamera, Shape};
use super::procedural::plane;
use crate::error::{Error, Result};

/// Size the largest extent of a normalised mesh is scaled to.
const NORMALISED_EXTENT: f32 = 2.0;

/// Half size of the ground plane added under a normalised mesh: three mesh
/// sizes either way, so contact shadows and the horizon both stay on ground.
const GROUND_HALF_SIZE: f32 = 6.0;

/// Which axis of the file points up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UpAxis {
    /// +y is up (most OBJ exporters); coordinates are kept.
    #[default]
    Y,
    /// +z is up (CAD tools, Blender without axis conversion); the mesh is
    /// rotated -90° about x so file +z becomes +y.
    Z,
}

impl std::str::FromStr for UpAxis {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        match s {
            "y" | "Y" => Ok(UpAxis::Y),
            "z" | "Z" => Ok(UpAxis::Z),
            _ => Err(Error::InvalidInput {
                what: "up axis",
                problem: format!("'{s}'; use y or z"),
            }),
        }
    }
}

/// How [`load_obj`] places the mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ObjOptions {
    /// Keep the file's own coordinates: no centring, scaling or ground plane.
    /// Off: the mesh is centred on x/z, rests on y = 0, its largest extent is
    /// 2 units and a ground plane lies under it, so every file looks alike to
    /// the AO passes.
    pub as_is: bool,
    /// The file's up axis. Never guessed from the bounds (a flat mesh would
    /// fool any guess); honoured with and without `as_is`, since it describes
    /// the file rather than a normalisation.
    pub up: UpAxis,
}

/// The largest OBJ file `load_obj` reads: 64 times the largest shared
/// scene, and far beyond what the ray tracer builds a hierarchy for in a
/// test's time; a bound so that a device named as a scene cannot fill
/// memory.
pub const MAX_OBJ_BYTES: u64 = 256 << 20;

/// Loads an OBJ file as a scene: one [`Shape::Triangles`] part (and, unless
/// `options.as_is`, a [`Shape::Plane`] ground part) and a camera framing the
/// mesh.
///
/// Normals come from the file when every face vertex names a usable one;
/// otherwise each triangle gets its own flat normal on its own three
/// vertices, because AO needs geometric normals and sharp creases. Triangles
/// of zero area are dropped. Materials and texture coordinates are ignored.
pub fn load_obj(path: &Path, options: ObjOptions) -> Result<Scene> {
    let bytes = crate::fs::read_input(path, "reading OBJ file", MAX_OBJ_BYTES)?;
    from_bytes(path, &bytes, options)
}

/// Everything after reading the file; `path` only names it in errors.
fn from_bytes(path: &Path, bytes: &[u8], options: ObjOptions) -> Result<Scene> {
    let text = decode(path, bytes)?;
    let checked = precheck(path, text)?;
    let mesh = parse(path, &checked)?;
    let mesh = match options.up {
        UpAxis::Y => mesh,
        UpAxis::Z => mesh.transformed(Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2)),
    };
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "obj".to_owned());
    let scene = if options.as_is {
        as_is_scene(path, &name, mesh)?
    } else {
        normalised_scene(path, &name, mesh)?
    };
    scene
        .mesh
        .validate()
        .map_err(|e| bad_file(path, e.to_string()))?;
    Ok(scene)
}

fn bad_file(path: &Path, problem: String) -> Error {
    Error::InvalidInput {
        what: "OBJ file",
        problem: format!("'{}': {problem}", path.display()),
    }
}

fn decode<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a str> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        bad_file(
            path,
            format!("byte {at} (line {line}) is not UTF-8; OBJ is a text format, so this is probably not an OBJ file, or re-export it as UTF-8/ASCII"),
        )
    })?;
    Ok(text.strip_prefix('\u{feff}').unwrap_or(text))
}

/// The file reduced to the lines that carry geometry, after checking them.
struct Checked {
    /// Only `v`, `vn` and `f` lines: tobj then has no texture coordinates,
    /// lines or material files to trip over, and reads no other file.
    text: String,
    faces: usize,
    /// Whether every face vertex names a normal.
    all_normals: bool,
    /// The largest side of the vertices' bounding box, from the file's
    /// numbers in f64: what the file means even where f32 rounds it to 0.
    extent: f64,
}

/// Checks every face index against the vertex counts and every coordinate for
/// finiteness. tobj would accept NaN, and a huge or relative-out-of-range
/// index makes its index arithmetic overflow.
fn precheck(path: &Path, text: &str) -> Result<Checked> {
    let (total_v, total_vt, total_vn) = text.lines().fold((0usize, 0usize, 0usize), |c, line| {
        match line.split_whitespace().next() {
            Some("v") => (c.0 + 1, c.1, c.2),
            Some("vt") => (c.0, c.1 + 1, c.2),
            Some("vn") => (c.0, c.1, c.2 + 1),
            _ => c,
        }
    });
    let mut kept = String::with_capacity(text.len());
    let (mut seen_v, mut seen_vt, mut seen_vn) = (0usize, 0usize, 0usize);
    let (mut faces, mut all_normals) = (0usize, true);
    let mut bounds: Option<(DVec3, DVec3)> = None;
    for (number, line) in text.lines().enumerate() {
        let at = |problem: String| bad_file(path, format!("line {}: {problem}", number + 1));
        let mut words = line.split_whitespace();
        match words.next() {
            Some(kind @ ("v" | "vn")) => {
                // Unparsable numbers are left to tobj, which names the
                // malformed line kind; only what tobj would let through is
                // checked here.
                if let Some(bad) = words
                    .take(3)
                    .filter_map(|w| w.parse::<f32>().ok())
                    .find(|c| !c.is_finite())
                {
                    return Err(at(format!(
                        "coordinate {bad} is not a finite number; fix or remove this {} line",
                        if kind == "v" { "vertex" } else { "normal" }
                    )));
                }
                if kind == "v" {
                    seen_v += 1;
                    let c: Vec<f64> = line
                        .split_whitespace()
                        .skip(1)
                        .take(4)
                        .map_while(|w| w.parse::<f64>().ok())
                        .collect();
                    if c.len() >= 3 {
                        // Seven numbers are a position and a colour, four
                        // a homogeneous position that tobj divides by w.
                        let homogeneous = line.split_whitespace().count() == 5;
                        let w = if homogeneous {
                            c.get(3).copied().unwrap_or(1.0)
                        } else {
                            1.0
                        };
                        let p = DVec3::new(c[0], c[1], c[2]) / w;
                        if p.is_finite() {
                            bounds =
                                Some(bounds.map_or((p, p), |(lo, hi): (DVec3, DVec3)| {
                                    (lo.min(p), hi.max(p))
                                }));
                        }
                    }
                    // Vertex colours are dropped: tobj rejects a file where
                    // only some vertices carry them, and AO has no use for them.
                    let tokens: Vec<&str> = line.split_whitespace().collect();
                    if tokens.len() == 7 {
                        kept.push_str(&tokens[..4].join(" "));
                        kept.push('\n');
                        continue;
                    }
                } else {
                    seen_vn += 1;
                }
            }
            Some("vt") => {
                seen_vt += 1;
                continue;
            }
            Some("f") => {
                let mut count = 0;
                for word in words {
                    count += 1;
                    let parts: Vec<&str> = word.split('/').collect();
                    if parts.len() > 3 {
                        return Err(at(format!(
                            "face vertex '{word}' has more than three indices; use v, v/vt, v//vn or v/vt/vn"
                        )));
                    }
                    let kinds = [
                        (("vertex", "vertices"), total_v, seen_v),
                        (
                            ("texture coordinate", "texture coordinates"),
                            total_vt,
                            seen_vt,
                        ),
                        (("normal", "normals"), total_vn, seen_vn),
                    ];
                    for (part, (kind, total, seen)) in parts.iter().zip(kinds) {
                        if !part.is_empty() {
                            check_index(part, kind, total, seen).map_err(&at)?;
                        }
                    }
                    all_normals &= parts.get(2).is_some_and(|p| !p.is_empty());
                }
                if count < 3 {
                    return Err(at(format!(
                        "a face with {count} vertices; faces need at least 3 (the file may be truncated)"
                    )));
                }
                faces += 1;
            }
            _ => continue,
        }
        kept.push_str(line);
        kept.push('\n');
    }
    Ok(Checked {
        text: kept,
        faces,
        all_normals: all_normals && total_vn > 0,
        extent: bounds.map_or(0.0, |(lo, hi)| (hi - lo).max_element()),
    })
}

/// OBJ indices count from 1; negative ones count back from the elements
/// defined so far. Positive ones may name elements defined later in the
/// file, as tobj resolves them after reading it all.
fn check_index(
    word: &str,
    (kind, kinds): (&str, &str),
    total: usize,
    seen: usize,
) -> std::result::Result<(), String> {
    use std::num::IntErrorKind;
    let index = match word.parse::<i64>() {
        Ok(i) => i,
        Err(e)
            if matches!(
                e.kind(),
                IntErrorKind::PosOverflow | IntErrorKind::NegOverflow
            ) =>
        {
            return Err(format!(
                "{kind} index {word} is too large for any file; the face is corrupt, fix or remove it"
            ))
        }
        // Not a number at all: tobj reports it as a face parse error.
        Err(_) => return Ok(()),
    };
    let fits = match index {
        0 => false,
        i if i > 0 => usize::try_from(i).is_ok_and(|i| i <= total),
        i => usize::try_from(i.unsigned_abs()).is_ok_and(|back| back <= seen),
    };
    if fits {
        Ok(())
    } else if index == 0 {
        Err(format!("{kind} index 0; OBJ indices start at 1"))
    } else if index > 0 {
        Err(format!(
            "{kind} index {index}, but the file has {total} {kinds}; the face names data that is not there"
        ))
    } else {
        Err(format!(
            "relative {kind} index {index}, but only {seen} {kinds} come before this line"
        ))
    }
}

fn parse(path: &Path, checked: &Checked) -> Result<Mesh> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut Cursor::new(checked.text.as_bytes()), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| {
        bad_file(
            path,
            format!("{e} (reported by the OBJ parser); the file is malformed or truncated: check its v, vn and f lines or re-export it"),
        )
    })?;

    // After tobj, so a file cut short in its vertex list reports the broken
    // line rather than the missing faces.
    if checked.faces == 0 {
        return Err(bad_file(
            path,
            "contains no faces ('f' lines); AO needs a surface, so give a triangle or polygon mesh (point clouds and lines are not enough)".to_owned(),
        ));
    }
    // Below f32's normal range precision is absolute (steps of 1.4e-45), so
    // a mesh that small was already rounded out of shape, or to a point, by
    // reading it as f32; no rescaling afterwards brings the shape back.
    // Within the normal range f32 rounds relative to each number, so a
    // uniformly small mesh is as exact as a unit one and normalises as well.
    let smallest = f64::from(f32::MIN_POSITIVE);
    if checked.extent > 0.0 && checked.extent < smallest {
        let bits = (checked.extent / f64::from(f32::from_bits(1)))
            .log2()
            .floor()
            .max(0.0);
        return Err(bad_file(
            path,
            format!(
                "the mesh is too small to represent: its extent {:e} underflows f32, whose normal numbers start at {smallest:.2e} (f32 keeps {bits} of its 24 bits there, or rounds to 0); export it in larger units (scale it by 1e{} or more)",
                checked.extent,
                (smallest / checked.extent).log10().ceil() as i32
            ),
        ));
    }
    let mut smooth = Mesh::new();
    for model in &models {
        let m = &model.mesh;
        let normals_ok = m.normals.len() == m.positions.len();
        let part = Mesh {
            positions: m
                .positions
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2]])
                .collect(),
            normals: if normals_ok {
                m.normals
                    .chunks_exact(3)
                    .map(|n| [n[0], n[1], n[2]])
                    .collect()
            } else {
                Vec::new()
            },
            indices: m.indices.clone(),
        };
        smooth.append(&part);
    }
    if let Some(p) = smooth
        .positions
        .iter()
        .find(|p| !p.iter().all(|c| c.is_finite()))
    {
        // The per-line check catches NaN literals; this catches `v x y z w`
        // whose w division overflowed.
        return Err(bad_file(
            path,
            format!(
                "a vertex evaluates to {p:?}; positions must be finite (check the w components)"
            ),
        ));
    }

    // File normals only when all of them are usable: mixing them with
    // computed flat ones would put smooth and faceted shading side by side.
    let file_normals: Option<Vec<[f32; 3]>> =
        if checked.all_normals && smooth.normals.len() == smooth.positions.len() {
            smooth
                .normals
                .iter()
                .map(|&n| {
                    let n = Vec3::from(n);
                    let len = n.length();
                    (len.is_finite() && len > 0.0).then(|| (n / len).to_array())
                })
                .collect()
        } else {
            None
        };
    let mesh = match file_normals {
        Some(normals) => drop_degenerate(Mesh { normals, ..smooth }),
        None => flat(&smooth),
    };
    if mesh.triangle_count() == 0 {
        return Err(bad_file(
            path,
            format!(
                "contains no faces with non-zero area ({} face lines, all degenerate); AO needs a surface",
                checked.faces
            ),
        ));
    }
    Ok(mesh)
}

/// Twice the triangle's area relative to its longest edge squared; below f32
/// precision the triangle is a sliver whose normal is noise.
fn is_degenerate(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> bool {
    let (a, b, c) = (
        Vec3::from(a).as_dvec3(),
        Vec3::from(b).as_dvec3(),
        Vec3::from(c).as_dvec3(),
    );
    let area2 = (b - a).cross(c - a).length();
    let longest = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    area2.is_nan() || area2 <= f64::from(f32::EPSILON) * longest
}

fn corners(mesh: &Mesh, tri: &[u32]) -> Option<[[f32; 3]; 3]> {
    Some([
        *mesh.positions.get(*tri.first()? as usize)?,
        *mesh.positions.get(*tri.get(1)? as usize)?,
        *mesh.positions.get(*tri.get(2)? as usize)?,
    ])
}

fn drop_degenerate(mut mesh: Mesh) -> Mesh {
    let kept: Vec<u32> = mesh
        .indices
        .chunks_exact(3)
        .filter(|tri| corners(&mesh, tri).is_some_and(|[a, b, c]| !is_degenerate(a, b, c)))
        .flatten()
        .copied()
        .collect();
    mesh.indices = kept;
    mesh
}

/// One vertex per triangle corner so each triangle keeps its own normal.
fn flat(mesh: &Mesh) -> Mesh {
    let mut out = Mesh::new();
    for tri in mesh.indices.chunks_exact(3) {
        let Some([a, b, c]) = corners(mesh, tri) else {
            continue;
        };
        if is_degenerate(a, b, c) {
            continue;
        }
        let (da, db, dc) = (
            Vec3::from(a).as_dvec3(),
            Vec3::from(b).as_dvec3(),
            Vec3::from(c).as_dvec3(),
        );
        // In f64: the cross product of large f32 coordinates can overflow f32.
        let n = (db - da).cross(dc - da).normalize().as_vec3().to_array();
        let base = out.positions.len() as u32;
        out.positions.extend([a, b, c]);
        out.normals.extend([n; 3]);
        out.indices.extend([base, base + 1, base + 2]);
    }
    out
}

fn bounds_of(path: &Path, mesh: &Mesh) -> Result<(Vec3, Vec3)> {
    mesh.bounds()
        .ok_or_else(|| bad_file(path, "contains no vertices".to_owned()))
}

fn as_is_scene(path: &Path, name: &str, mesh: Mesh) -> Result<Scene> {
    let (lo, hi) = bounds_of(path, &mesh)?;
    if !(hi - lo).is_finite() {
        return Err(bad_file(
            path,
            format!("its bounds {lo}..{hi} span more than f32 can represent, so they cannot be kept as they are; load it normalised (without --mesh-as-is) or rescale the mesh"),
        ));
    }
    let camera = SceneCamera::framing(lo, hi).map_err(|e| bad_file(path, e.to_string()))?;
    let mut scene = Scene::empty(name, camera);
    scene.add(Shape::Triangles, &mesh);
    Ok(scene)
}

fn normalised_scene(path: &Path, name: &str, mesh: Mesh) -> Result<Scene> {
    let (lo, hi) = bounds_of(path, &mesh)?;
    // In f64: a mesh across most of f32's range has a size f32 overflows
    // on, and one near the bottom of it a scale f32 overflows on.
    let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
    let scale = f64::from(NORMALISED_EXTENT) / (hi - lo).max_element();
    let center = (lo + hi) * 0.5;
    let to_origin = DVec3::new(-center.x, -lo.y, -center.z);
    let mesh = Mesh {
        positions: mesh
            .positions
            .iter()
            .map(|&p| {
                ((Vec3::from(p).as_dvec3() + to_origin) * scale)
                    .as_vec3()
                    .to_array()
            })
            .collect(),
        // A uniform scale and a move leave unit normals as they are.
        ..mesh
    };
    let (lo, hi) = bounds_of(path, &mesh)?;
    let mut camera = SceneCamera::framing(lo, hi)?;
    // The ground reaches 6 units out; a fixed range keeps depth precision
    // the same as the built-in scenes'.
    camera.near = 0.1;
    camera.far = 100.0;
    let mut scene = Scene::empty(name, camera);
    scene.add(Shape::Triangles, &mesh);
    scene.add(
        Shape::Plane {
            center_y: 0.0,
            half_size: GROUND_HALF_SIZE,
        },
        &plane(0.0, GROUND_HALF_SIZE)?,
    );
    Ok(scene)
}

#[cfg(test)]
mod tests;
