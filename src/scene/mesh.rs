//! The CPU form of a scene: an indexed triangle mesh, the shapes it was built
//! from, and the camera that frames it.

use std::ops::Range;

use glam::{DMat3, DVec3, Mat3, Mat4, Vec3};

use crate::error::{Error, Result};

/// How far a normal's length may stray from 1 before [`Mesh::validate`]
/// rejects it. Loose enough for normals renormalised in f32 after a
/// transform, tight enough to catch unnormalised input.
const UNIT_TOLERANCE: f32 = 1e-3;

/// Triangle mesh with per-vertex position and normal (world space, y up).
///
/// Triangles wind counter-clockwise seen from the side their normals point
/// to, so `(b - a) × (c - a)` agrees with the vertex normals; a raster pass
/// can cull back faces with that convention.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<[f32; 3]>,
    /// Three indices into `positions` per triangle.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Self::default()
    }

    /// A square of side 2·half centred at `c`, spanned by unit axes `u`
    /// and `v`, facing `u × v`: the closed-form test scenes' building block.
    pub fn quad(c: Vec3, u: Vec3, v: Vec3, half: f32) -> Self {
        let n = u.cross(v).normalize();
        let p = [
            c - u * half - v * half,
            c + u * half - v * half,
            c + u * half + v * half,
            c - u * half + v * half,
        ];
        Self {
            positions: p.iter().map(|x| x.to_array()).collect(),
            normals: vec![n.to_array(); 4],
            indices: vec![0, 1, 2, 0, 2, 3],
        }
    }

    /// Appends `other`'s vertices and triangles; its indices are offset so
    /// they keep naming its own vertices.
    pub fn append(&mut self, other: &Mesh) {
        // A mesh past u32::MAX vertices cannot be allocated in practice; the
        // saturated offset makes such indices fail `validate` instead of
        // wrapping silently onto other vertices.
        let offset = u32::try_from(self.positions.len()).unwrap_or(u32::MAX);
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.indices
            .extend(other.indices.iter().map(|&i| i.saturating_add(offset)));
    }

    /// The mesh moved by `m`. Normals go through the cofactor matrix (the
    /// inverse-transpose up to scale, defined even when `m` is singular) and
    /// are renormalised; a mirroring `m` also reverses the winding so it
    /// still agrees with the normals.
    ///
    /// A singular or non-finite `m` leaves normals it cannot define as zero or
    /// NaN, which [`Mesh::validate`] reports.
    pub fn transformed(&self, m: Mat4) -> Mesh {
        // In f64: the cofactor scales normals by the square of the
        // transform's scale, which leaves f32's range (a scale of 1e-12
        // squares to 1e-24, whose length squared underflows) long before
        // the transform itself does.
        let linear = Mat3::from_mat4(m).as_dmat3();
        let det = linear.determinant();
        let (a, b, c) = (linear.x_axis, linear.y_axis, linear.z_axis);
        // Columns of det(M)·M^-T; multiplying by sign(det) keeps normals
        // pointing out of mirrored solids.
        let sign = if det < 0.0 { -1.0 } else { 1.0 };
        let cofactor = DMat3::from_cols(b.cross(c), c.cross(a), a.cross(b)) * sign;
        let positions = self
            .positions
            .iter()
            .map(|&p| m.transform_point3(Vec3::from(p)).to_array())
            .collect();
        let normals = self
            .normals
            .iter()
            .map(|&n| {
                let t = cofactor * Vec3::from(n).as_dvec3();
                let len = t.length();
                if len > 0.0 {
                    (t / len).as_vec3().to_array()
                } else {
                    t.as_vec3().to_array()
                }
            })
            .collect();
        let mut indices = self.indices.clone();
        if det < 0.0 {
            for tri in indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        }
        Mesh {
            positions,
            normals,
            indices,
        }
    }

    /// Axis-aligned bounds (min, max) of all positions; `None` when there are
    /// none.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        bounds_of(self.positions.iter().copied())
    }

    /// Bounds of the vertices that `triangles` (a range of triangle numbers)
    /// use; `None` when the range names no triangle of this mesh.
    pub fn triangle_bounds(&self, triangles: Range<usize>) -> Option<(Vec3, Vec3)> {
        let start = triangles.start.saturating_mul(3);
        let end = triangles.end.saturating_mul(3).min(self.indices.len());
        let indices = self.indices.get(start..end)?;
        bounds_of(
            indices
                .iter()
                .filter_map(|&i| self.positions.get(i as usize).copied()),
        )
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Checks what a GPU upload relies on: one normal per position, whole
    /// triangles, indices in range, finite positions and unit normals.
    pub fn validate(&self) -> Result<()> {
        let bad = |problem: String| {
            Err(Error::InvalidInput {
                what: "mesh",
                problem,
            })
        };
        if self.normals.len() != self.positions.len() {
            return bad(format!(
                "it has {} positions but {} normals; give every vertex exactly one normal",
                self.positions.len(),
                self.normals.len()
            ));
        }
        if self.indices.len() % 3 != 0 {
            return bad(format!(
                "it has {} indices, not a multiple of 3; every triangle needs exactly three",
                self.indices.len()
            ));
        }
        if let Some((at, &i)) = self
            .indices
            .iter()
            .enumerate()
            .find(|&(_, &i)| i as usize >= self.positions.len())
        {
            return bad(format!(
                "index {at} is {i} but there are only {} vertices; indices must name existing vertices",
                self.positions.len()
            ));
        }
        if let Some((v, p)) = self
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
        {
            return bad(format!(
                "vertex {v} has position {p:?}; positions must be finite numbers"
            ));
        }
        if let Some((v, n)) = self.normals.iter().enumerate().find(|(_, &n)| {
            let error = (Vec3::from(n).length() - 1.0).abs();
            error.is_nan() || error > UNIT_TOLERANCE
        }) {
            return bad(format!(
                "vertex {v} has normal {n:?}, which is not unit length; normalise normals (a singular transform also leaves them undefined)"
            ));
        }
        Ok(())
    }
}

fn bounds_of(points: impl Iterator<Item = [f32; 3]>) -> Option<(Vec3, Vec3)> {
    points.fold(None, |acc, p| {
        let p = Vec3::from(p);
        Some(match acc {
            None => (p, p),
            Some((lo, hi)) => (lo.min(p), hi.max(p)),
        })
    })
}

/// The analytic form of one part of a scene, kept next to its triangles so a
/// CPU ray tracer can intersect the exact shape (or the same triangles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A solid axis-aligned box seen from outside.
    Box {
        /// Centre.
        center: Vec3,
        /// Half the size along each axis.
        half_extents: Vec3,
    },
    /// An axis-aligned box seen from inside (room walls, floor, ceiling).
    InwardBox {
        /// Centre.
        center: Vec3,
        /// Half the size along each axis.
        half_extents: Vec3,
    },
    /// A sphere; its triangles are a tessellation of it.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// A square ground quad facing +y, centred on the y axis.
    Plane {
        /// Height of the quad.
        center_y: f32,
        /// Half the side length.
        half_size: f32,
    },
    /// Solid steps climbing along -z; see
    /// [`procedural::staircase_boxes`](super::procedural::staircase_boxes)
    /// for the boxes it is made of.
    Staircase {
        /// Centre of the bottom front edge of the first step.
        origin: Vec3,
        /// Number of steps.
        steps: u32,
        /// Width of each step along x.
        step_width: f32,
        /// Rise of each step.
        step_height: f32,
        /// Run of each step along -z.
        step_depth: f32,
    },
    /// Triangles with no analytic form, such as a loaded OBJ mesh.
    Triangles,
}

/// One part of a scene: its shape and the triangles of [`Scene::mesh`] that
/// draw it.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The analytic shape.
    pub shape: Shape,
    /// Triangle numbers (not index offsets) in the scene's mesh.
    pub triangles: Range<usize>,
}

/// A scene: one mesh plus the analytic primitives it was built from (for a
/// CPU ray tracer later), and a default camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Built-in name or the OBJ file's stem.
    pub name: String,
    /// All parts' triangles in one mesh, ready for one upload.
    pub mesh: Mesh,
    /// The parts in the order their triangles appear in `mesh`.
    pub parts: Vec<Part>,
    /// A camera that frames the interesting part of the scene.
    pub camera: SceneCamera,
}

impl Scene {
    /// An empty scene to add parts to.
    pub(crate) fn empty(name: &str, camera: SceneCamera) -> Self {
        Scene {
            name: name.to_owned(),
            mesh: Mesh::new(),
            parts: Vec::new(),
            camera,
        }
    }

    /// Near and far plane distances for a perspective camera at `eye` with
    /// a vertical field of view of `fov_y_degrees` and `aspect` (width over
    /// height), looking anywhere: nothing of the scene in view lies nearer
    /// than near or beyond far. `None` when the scene has no triangles or
    /// all of them lie at `eye`.
    ///
    /// Each part is bounded by its box (an inward box by its walls when the
    /// eye is inside). Near is the closest box's distance times the cosine of
    /// the view's corner angle, since a point off the axis is nearer in depth
    /// than in distance; with the eye inside a box it is far / 100000, which
    /// reversed-Z depth still resolves (its precision is relative). Far is
    /// the farthest box corner's distance. Both have a 1% margin.
    ///
    /// [`Scene::camera`]'s planes suit its own eye; this is for any other.
    pub fn clip_planes(&self, eye: Vec3, fov_y_degrees: f32, aspect: f32) -> Option<(f32, f32)> {
        if !eye.is_finite() {
            return None;
        }
        // In f64: squared distances of f32 coordinates can overflow f32.
        let p = eye.as_dvec3();
        let (mut closest, mut farthest) = (f64::INFINITY, 0.0f64);
        for part in &self.parts {
            let Some((lo, hi)) = self.mesh.triangle_bounds(part.triangles.clone()) else {
                continue;
            };
            let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
            let inside = p.cmpge(lo).all() && p.cmple(hi).all();
            let distance = match part.shape {
                Shape::InwardBox { .. } if inside => (p - lo).min(hi - p).min_element(),
                _ => (lo - p).max(p - hi).max(DVec3::ZERO).length(),
            };
            closest = closest.min(distance);
            farthest = farthest.max((p - lo).abs().max((hi - p).abs()).length());
        }
        if !(farthest > 0.0 && farthest.is_finite()) {
            return None;
        }
        let tan_y = (f64::from(fov_y_degrees).to_radians() * 0.5).tan();
        let tan_x = tan_y * f64::from(aspect);
        let corner_cos = 1.0 / (1.0 + tan_y * tan_y + tan_x * tan_x).sqrt();
        let far = farthest * 1.01;
        let near = (closest * corner_cos * 0.99).max(far * 1e-5);
        let (near, far) = (near as f32, far as f32);
        (near > 0.0 && far > near && far.is_finite()).then_some((near, far))
    }

    /// Appends `mesh` as one part with `shape`.
    pub(crate) fn add(&mut self, shape: Shape, mesh: &Mesh) {
        let first = self.mesh.triangle_count();
        self.mesh.append(mesh);
        self.parts.push(Part {
            shape,
            triangles: first..self.mesh.triangle_count(),
        });
    }
}

/// A perspective camera in world space with y up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneCamera {
    /// Eye position.
    pub eye: Vec3,
    /// Point the camera looks at.
    pub target: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_degrees: f32,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

impl SceneCamera {
    /// The world-to-view matrix (right-handed, y up).
    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.target, Vec3::Y)
    }

    /// An AO camera seeing the scene from here through `projection`.
    pub fn with_projection(&self, projection: Mat4) -> Result<crate::ao::Camera> {
        crate::ao::Camera::from_projection(projection)?.with_view(self.view())
    }

    /// A camera above and in front (+z) of the box `min`..`max` that fits its
    /// bounding sphere in a 60° view; near and far scale with the box, so the
    /// depth range suits meshes of any size.
    pub fn framing(min: Vec3, max: Vec3) -> Result<SceneCamera> {
        if !(min.is_finite() && max.is_finite() && min.cmple(max).all()) {
            return Err(Error::InvalidInput {
                what: "camera bounds",
                problem: format!(
                    "{min}..{max} is not a finite box with min <= max; pass the mesh's bounds"
                ),
            });
        }
        const FOV_Y_DEGREES: f32 = 60.0;
        let target = (min + max) * 0.5;
        // f32 squares the sides, which leaves its range for sides beyond
        // about 1e±19; f64 does not.
        let side = (max - min).max_element();
        let diagonal = if (1e-18..=1e18).contains(&side) {
            (max - min).length()
        } else {
            (max.as_dvec3() - min.as_dvec3()).length() as f32
        };
        let radius = (diagonal * 0.5).max(f32::MIN_POSITIVE);
        // 10% margin so silhouettes do not touch the image border.
        let distance = 1.1 * radius / (FOV_Y_DEGREES.to_radians() * 0.5).sin();
        // Looking down about 27°: floors and creases show, as for the
        // built-in scenes.
        let eye = target + Vec3::new(0.0, 0.5, 1.0).normalize() * distance;
        let camera = SceneCamera {
            eye,
            target,
            fov_y_degrees: FOV_Y_DEGREES,
            near: (distance - radius).max(distance * 0.01),
            far: (distance + radius) * 2.0,
        };
        let bad = |problem: String| {
            Err(Error::InvalidInput {
                what: "camera bounds",
                problem,
            })
        };
        if !(target.is_finite() && eye.is_finite() && camera.far.is_finite()) {
            return bad(format!(
                "{min}..{max} is too large to frame: the camera would stand beyond f32's range (3.4e38); scale the scene down"
            ));
        }
        if eye == target {
            return bad(format!(
                "{min}..{max} is too small for its distance from the origin: f32 cannot place a camera apart from its centre; move it near the origin or scale it up (an OBJ file loads normalised unless kept as it is)"
            ));
        }
        Ok(camera)
    }
}
