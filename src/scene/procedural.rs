//! Primitive meshes and the built-in scenes made of them. Boxes get flat
//! normals (their creases are what AO darkens), spheres smooth ones.

use glam::Vec3;

use super::mesh::{Mesh, Scene, SceneCamera, Shape};
use crate::error::{Error, Result};

/// Names accepted by [`builtin`].
pub const BUILTIN: [&str; 2] = ["room", "spheres"];

/// Most segments or rings a sphere may have: 1024 × 1024 is already two
/// million triangles, far past what screen-space AO can tell apart.
const MAX_SPHERE_DIVISIONS: u32 = 1024;

/// Most steps a staircase may have; more is a typo, not a scene.
const MAX_STEPS: u32 = 1024;

/// Tessellation of the built-in spheres: fine enough that facets do not show
/// up as AO banding at 1080p.
const SPHERE_SEGMENTS: u32 = 64;
const SPHERE_RINGS: u32 = 32;

fn invalid(what: &'static str, problem: String) -> Error {
    Error::InvalidInput { what, problem }
}

fn check_point(what: &'static str, p: Vec3) -> Result<()> {
    if p.is_finite() {
        Ok(())
    } else {
        Err(invalid(
            what,
            format!("{p} is not finite; pass finite coordinates"),
        ))
    }
}

fn check_positive(what: &'static str, v: f32) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            what,
            format!("{v} is not a positive finite number; sizes must be > 0"),
        ))
    }
}

fn check_half_extents(half_extents: Vec3) -> Result<()> {
    if half_extents.is_finite() && half_extents.cmpgt(Vec3::ZERO).all() {
        Ok(())
    } else {
        Err(invalid(
            "box half extents",
            format!("{half_extents} must be positive and finite on every axis; a zero or negative extent would turn the box inside out"),
        ))
    }
}

/// Six quads of four vertices each, so every face has its own flat normal.
fn box_faces(center: Vec3, half_extents: Vec3, inward: bool) -> Mesh {
    // (normal, u, v) with u × v = normal, so the quad (-u-v, +u-v, +u+v, -u+v)
    // winds counter-clockwise seen from outside.
    const FACES: [(Vec3, Vec3, Vec3); 6] = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::Y, Vec3::X),
    ];
    let mut mesh = Mesh::new();
    for (n, u, v) in FACES {
        let base = mesh.positions.len() as u32;
        let (n_h, u_h, v_h) = (n * half_extents, u * half_extents, v * half_extents);
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            mesh.positions
                .push((center + n_h + u_h * su + v_h * sv).to_array());
            mesh.normals.push(if inward { -n } else { n }.to_array());
        }
        let quad: [u32; 6] = if inward {
            [0, 2, 1, 0, 3, 2]
        } else {
            [0, 1, 2, 0, 2, 3]
        };
        mesh.indices.extend(quad.iter().map(|i| base + i));
    }
    mesh
}

/// A closed axis-aligned box with outward flat normals.
pub fn box_mesh(center: Vec3, half_extents: Vec3) -> Result<Mesh> {
    check_point("box center", center)?;
    check_half_extents(half_extents)?;
    Ok(box_faces(center, half_extents, false))
}

/// An axis-aligned box seen from inside: normals point to its centre, for the
/// walls, floor and ceiling of a room.
pub fn inward_box(center: Vec3, half_extents: Vec3) -> Result<Mesh> {
    check_point("box center", center)?;
    check_half_extents(half_extents)?;
    Ok(box_faces(center, half_extents, true))
}

/// A UV sphere with smooth outward normals; `segments` around the y axis
/// (at least 3) and `rings` from pole to pole (at least 2).
pub fn sphere(center: Vec3, radius: f32, segments: u32, rings: u32) -> Result<Mesh> {
    check_point("sphere center", center)?;
    check_positive("sphere radius", radius)?;
    if !(3..=MAX_SPHERE_DIVISIONS).contains(&segments)
        || !(2..=MAX_SPHERE_DIVISIONS).contains(&rings)
    {
        return Err(invalid(
            "sphere tessellation",
            format!("{segments} segments and {rings} rings; use 3..={MAX_SPHERE_DIVISIONS} segments and 2..={MAX_SPHERE_DIVISIONS} rings"),
        ));
    }
    let mut mesh = Mesh::new();
    // The seam column is duplicated (s = segments) so the mesh could carry
    // texture coordinates later without re-indexing.
    for r in 0..=rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = std::f32::consts::TAU * s as f32 / segments as f32;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            mesh.positions.push((center + n * radius).to_array());
            mesh.normals.push(n.normalize().to_array());
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let a = r * row + s;
            let (b, c, d) = (a + row, a + 1, a + row + 1);
            // At the poles one triangle of each quad has zero area; leave it
            // out rather than feed degenerate triangles to the rasteriser.
            if r != 0 {
                mesh.indices.extend([a, c, b]);
            }
            if r != rings - 1 {
                mesh.indices.extend([c, d, b]);
            }
        }
    }
    Ok(mesh)
}

/// A square ground quad at height `center_y`, centred on the y axis, facing +y.
pub fn plane(center_y: f32, half_size: f32) -> Result<Mesh> {
    if !center_y.is_finite() {
        return Err(invalid(
            "plane height",
            format!("{center_y} is not finite; pass a finite height"),
        ));
    }
    check_positive("plane half size", half_size)?;
    let h = half_size;
    Ok(Mesh {
        positions: vec![
            [-h, center_y, -h],
            [-h, center_y, h],
            [h, center_y, h],
            [h, center_y, -h],
        ],
        normals: vec![[0.0, 1.0, 0.0]; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
    })
}

/// The (centre, half extents) of each solid step of [`staircase`]: step `i`
/// stands on `origin.y`, is `(i + 1) * step_height` tall and lies
/// `i * step_depth` further along -z than the first.
pub fn staircase_boxes(
    origin: Vec3,
    steps: u32,
    step_width: f32,
    step_height: f32,
    step_depth: f32,
) -> Result<Vec<(Vec3, Vec3)>> {
    check_point("staircase origin", origin)?;
    check_positive("staircase step width", step_width)?;
    check_positive("staircase step height", step_height)?;
    check_positive("staircase step depth", step_depth)?;
    if !(1..=MAX_STEPS).contains(&steps) {
        return Err(invalid(
            "staircase steps",
            format!("{steps} steps; use 1..={MAX_STEPS}"),
        ));
    }
    Ok((0..steps)
        .map(|i| {
            let top = (i + 1) as f32 * step_height;
            let front = origin.z - i as f32 * step_depth;
            let center = Vec3::new(origin.x, origin.y + top * 0.5, front - step_depth * 0.5);
            (
                center,
                Vec3::new(step_width * 0.5, top * 0.5, step_depth * 0.5),
            )
        })
        .collect())
}

/// Solid steps climbing along -z from `origin`, the centre of the first
/// step's bottom front edge; `step_width` is along x. Rotate the result with
/// [`Mesh::transformed`] for other directions.
pub fn staircase(
    origin: Vec3,
    steps: u32,
    step_width: f32,
    step_height: f32,
    step_depth: f32,
) -> Result<Mesh> {
    let mut mesh = Mesh::new();
    // Solid boxes rather than one extruded profile: the faces they share lie
    // behind the lower step, so no raster or ray ever sees them.
    for (center, half) in staircase_boxes(origin, steps, step_width, step_height, step_depth)? {
        mesh.append(&box_mesh(center, half)?);
    }
    Ok(mesh)
}

/// A built-in scene by name (see [`BUILTIN`]).
pub fn builtin(name: &str) -> Result<Scene> {
    match name {
        "room" => room(),
        "spheres" => spheres(),
        _ => Err(invalid(
            "scene name",
            format!(
                "unknown scene '{name}'; the built-in scenes are {}, or pass a path ending in .obj",
                BUILTIN.join(", ")
            ),
        )),
    }
}

fn add_box(scene: &mut Scene, center: Vec3, half_extents: Vec3) -> Result<()> {
    scene.add(
        Shape::Box {
            center,
            half_extents,
        },
        &box_mesh(center, half_extents)?,
    );
    Ok(())
}

fn add_sphere(scene: &mut Scene, center: Vec3, radius: f32) -> Result<()> {
    let mesh = sphere(center, radius, SPHERE_SEGMENTS, SPHERE_RINGS)?;
    scene.add(Shape::Sphere { center, radius }, &mesh);
    Ok(())
}

/// Sphere of `radius` resting on the floor at (x, z).
fn on_floor(x: f32, radius: f32, z: f32) -> Vec3 {
    Vec3::new(x, radius, z)
}

/// An 8 × 3 × 8 room: inward walls, floor and ceiling; boxes of several sizes
/// on the floor and against the walls; a staircase against the back wall;
/// spheres on the floor, against a box and on a box. Corners and creases at
/// scales from 0.1 to 3 units.
fn room() -> Result<Scene> {
    let mut scene = Scene::empty(
        "room",
        SceneCamera {
            eye: Vec3::new(0.0, 2.4, 3.6),
            target: Vec3::new(0.0, 0.6, -1.5),
            fov_y_degrees: 60.0,
            near: 0.1,
            far: 100.0,
        },
    );
    let (room_center, room_half) = (Vec3::new(0.0, 1.5, 0.0), Vec3::new(4.0, 1.5, 4.0));
    scene.add(
        Shape::InwardBox {
            center: room_center,
            half_extents: room_half,
        },
        &inward_box(room_center, room_half)?,
    );
    // Large low box in the back-left corner, touching both walls.
    add_box(
        &mut scene,
        Vec3::new(-3.0, 0.6, -3.4),
        Vec3::new(1.0, 0.6, 0.6),
    )?;
    // Tall cabinet against the right wall.
    add_box(
        &mut scene,
        Vec3::new(3.5, 0.9, 0.6),
        Vec3::new(0.5, 0.9, 0.7),
    )?;
    // Medium cube in the open and a small cube stacked on it.
    add_box(&mut scene, Vec3::new(-0.5, 0.35, -1.0), Vec3::splat(0.35))?;
    add_box(&mut scene, Vec3::new(-0.55, 0.85, -0.95), Vec3::splat(0.15))?;
    // A thin slab (shallow crease) and a few small cubes (fine creases).
    add_box(
        &mut scene,
        Vec3::new(0.2, 0.05, 1.2),
        Vec3::new(0.7, 0.05, 0.4),
    )?;
    add_box(&mut scene, Vec3::new(1.4, 0.1, -0.2), Vec3::splat(0.1))?;
    add_box(&mut scene, Vec3::new(1.65, 0.1, -0.2), Vec3::splat(0.1))?;
    add_box(
        &mut scene,
        Vec3::new(-3.9, 0.2, 1.0),
        Vec3::new(0.1, 0.2, 0.8),
    )?;

    // Six steps of 0.25 × 0.35 ending at the back wall (z = -4).
    let (origin, steps, width, rise, run) = (Vec3::new(2.2, 0.0, -1.9), 6, 1.2, 0.25, 0.35);
    scene.add(
        Shape::Staircase {
            origin,
            steps,
            step_width: width,
            step_height: rise,
            step_depth: run,
        },
        &staircase(origin, steps, width, rise, run)?,
    );

    add_sphere(&mut scene, on_floor(0.9, 0.5, 0.3), 0.5)?;
    add_sphere(&mut scene, on_floor(-1.7, 0.3, 0.6), 0.3)?;
    // Touches the medium cube's +x face (x = -0.15).
    add_sphere(&mut scene, on_floor(0.1, 0.25, -1.0), 0.25)?;
    // Resting on the large corner box (top at y = 1.2).
    add_sphere(&mut scene, Vec3::new(-3.0, 1.5, -3.4), 0.3)?;
    add_sphere(&mut scene, on_floor(2.6, 0.15, 1.9), 0.15)?;
    Ok(scene)
}

/// Spheres of radii 0.1 to 1.5 on a 10 × 10 ground plane; three pairs touch.
fn spheres() -> Result<Scene> {
    let mut scene = Scene::empty(
        "spheres",
        SceneCamera {
            eye: Vec3::new(0.0, 3.5, 6.5),
            target: Vec3::new(0.0, 0.6, 0.0),
            fov_y_degrees: 60.0,
            near: 0.1,
            far: 100.0,
        },
    );
    scene.add(
        Shape::Plane {
            center_y: 0.0,
            half_size: 5.0,
        },
        &plane(0.0, 5.0)?,
    );
    // Two spheres of radii R and r resting on the ground touch when their
    // centres are 2·sqrt(R·r) apart horizontally.
    add_sphere(&mut scene, on_floor(0.0, 1.0, 0.0), 1.0)?;
    add_sphere(&mut scene, on_floor(2.0 * 0.5f32.sqrt(), 0.5, 0.0), 0.5)?;
    add_sphere(&mut scene, on_floor(0.0, 0.25, 1.0), 0.25)?;
    add_sphere(&mut scene, on_floor(-1.0, 0.35, 2.2), 0.35)?;
    add_sphere(&mut scene, on_floor(-0.3, 0.35, 2.2), 0.35)?;
    add_sphere(&mut scene, on_floor(2.5, 1.5, -2.5), 1.5)?;
    add_sphere(&mut scene, on_floor(-2.4, 0.6, -0.8), 0.6)?;
    add_sphere(&mut scene, on_floor(1.2, 0.1, 1.6), 0.1)?;
    Ok(scene)
}
