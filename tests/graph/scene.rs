//! CPU scenes: primitives face the right way, built-in scenes are what they
//! claim, OBJ loading normalises real meshes and turns broken files into
//! errors. No device needed.
//!
//! The real meshes are read from the directory in `VKAO_SCENES`; without it
//! those tests print that they were skipped and pass.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use vkao::scene::procedural::{box_mesh, inward_box, plane, sphere, staircase};
use vkao::scene::{self, Mesh, ObjOptions, Part, Scene, Shape, UpAxis, BUILTIN};
use vkao::Error;

fn v(p: [f32; 3]) -> Vec3 {
    Vec3::from(p)
}

fn assert_unit_normals(mesh: &Mesh, what: &str) {
    assert_eq!(mesh.normals.len(), mesh.positions.len(), "{what}");
    for (i, n) in mesh.normals.iter().enumerate() {
        let len = v(*n).length();
        assert!(
            (len - 1.0).abs() < 1e-4,
            "{what}: normal {i} {n:?} has length {len}"
        );
    }
}

/// Every triangle's winding agrees with its vertex normals (the documented
/// counter-clockwise convention a rasteriser culls by).
fn assert_winding(mesh: &Mesh, what: &str) {
    for tri in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| v(mesh.positions[tri[k] as usize]));
        let face = (b - a).cross(c - a);
        let n: Vec3 = tri.iter().map(|&i| v(mesh.normals[i as usize])).sum();
        assert!(
            face.dot(n) > 0.0,
            "{what}: triangle {tri:?} winds against its normals"
        );
    }
}

/// `sign` = 1 for outward normals, -1 for inward ones.
fn assert_normals_face(mesh: &Mesh, center: Vec3, sign: f32, what: &str) {
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        let d = (v(*p) - center).dot(v(*n)) * sign;
        assert!(d > 0.0, "{what}: normal {n:?} at {p:?} faces the wrong way");
    }
}

fn assert_close(a: Vec3, b: Vec3, eps: f32, what: &str) {
    assert!((a - b).abs().max_element() <= eps, "{what}: {a} != {b}");
}

fn invalid_input(err: Error) -> (&'static str, String) {
    match err {
        Error::InvalidInput { what, problem } => (what, problem),
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

#[test]
fn primitives_face_outward_with_unit_normals() {
    let c = Vec3::new(0.5, 1.0, -2.0);
    let closed = [
        (
            "box",
            box_mesh(c, Vec3::new(1.0, 0.5, 2.0)).unwrap(),
            1.0,
            12,
        ),
        (
            "sphere",
            sphere(c, 0.75, 16, 8).unwrap(),
            1.0,
            2 * 16 * 8 - 2 * 16,
        ),
        (
            "inward box",
            inward_box(c, Vec3::new(4.0, 1.5, 4.0)).unwrap(),
            -1.0,
            12,
        ),
    ];
    for (what, mesh, sign, triangles) in &closed {
        mesh.validate().unwrap();
        assert_eq!(mesh.triangle_count(), *triangles, "{what}");
        assert_unit_normals(mesh, what);
        assert_normals_face(mesh, c, *sign, what);
        assert_winding(mesh, what);
    }
    let (lo, hi) = closed[0].1.bounds().unwrap();
    assert_close(lo, Vec3::new(-0.5, 0.5, -4.0), 1e-6, "box bounds");
    assert_close(hi, Vec3::new(1.5, 1.5, 0.0), 1e-6, "box bounds");
    let (lo, hi) = closed[1].1.bounds().unwrap();
    assert_close(lo, c - 0.75, 1e-5, "sphere bounds");
    assert_close(hi, c + 0.75, 1e-5, "sphere bounds");

    let ground = plane(0.25, 3.0).unwrap();
    ground.validate().unwrap();
    assert_eq!(ground.triangle_count(), 2);
    assert!(ground.normals.iter().all(|n| *n == [0.0, 1.0, 0.0]));
    assert_winding(&ground, "plane");
    let (lo, hi) = ground.bounds().unwrap();
    assert_eq!(
        (lo, hi),
        (Vec3::new(-3.0, 0.25, -3.0), Vec3::new(3.0, 0.25, 3.0))
    );

    let stairs = staircase(Vec3::ZERO, 4, 1.0, 0.2, 0.3).unwrap();
    stairs.validate().unwrap();
    assert_eq!(stairs.triangle_count(), 4 * 12);
    assert_winding(&stairs, "staircase");
    let (lo, hi) = stairs.bounds().unwrap();
    assert_close(lo, Vec3::new(-0.5, 0.0, -1.2), 1e-6, "staircase bounds");
    assert_close(hi, Vec3::new(0.5, 0.8, 0.0), 1e-6, "staircase bounds");
}

#[test]
fn primitives_reject_bad_sizes() {
    let cases = [
        box_mesh(Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0)).err(),
        box_mesh(Vec3::ZERO, Vec3::new(1.0, -1.0, 1.0)).err(),
        inward_box(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ONE).err(),
        sphere(Vec3::ZERO, 1.0, 2, 8).err(),
        sphere(Vec3::ZERO, 1.0, 8, 1).err(),
        sphere(Vec3::ZERO, 1.0, 8, 1_000_000).err(),
        sphere(Vec3::ZERO, f32::INFINITY, 8, 8).err(),
        sphere(Vec3::ZERO, -1.0, 8, 8).err(),
        plane(f32::NAN, 1.0).err(),
        plane(0.0, 0.0).err(),
        staircase(Vec3::ZERO, 0, 1.0, 1.0, 1.0).err(),
        staircase(Vec3::ZERO, 3, 1.0, f32::NAN, 1.0).err(),
    ];
    for (i, err) in cases.into_iter().enumerate() {
        let err = err.unwrap_or_else(|| panic!("case {i} was accepted"));
        let (_, problem) = invalid_input(err);
        assert!(!problem.is_empty());
    }
}

#[test]
fn mesh_append_transform_and_validate() {
    let a = box_mesh(Vec3::ZERO, Vec3::ONE).unwrap();
    let b = sphere(Vec3::new(3.0, 0.0, 0.0), 1.0, 8, 4).unwrap();
    let mut both = Mesh::new();
    both.append(&a);
    both.append(&b);
    both.validate().unwrap();
    assert_eq!(
        both.triangle_count(),
        a.triangle_count() + b.triangle_count()
    );
    assert_eq!(
        both.indices[a.indices.len()],
        b.indices[0] + a.positions.len() as u32
    );
    assert_eq!(Mesh::new().bounds(), None);

    // Non-uniform scale: box normals stay axis-aligned (inverse-transpose);
    // a mirror keeps winding and outward normals consistent.
    let m = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0))
        * Mat4::from_rotation_y(0.7)
        * Mat4::from_scale(Vec3::new(3.0, 0.5, 1.0));
    let moved = a.transformed(m);
    moved.validate().unwrap();
    assert_normals_face(&moved, Vec3::new(1.0, 2.0, 3.0), 1.0, "transformed box");
    assert_winding(&moved, "transformed box");
    let mirrored = b.transformed(Mat4::from_scale(Vec3::new(-1.0, 2.0, 1.0)));
    mirrored.validate().unwrap();
    assert_normals_face(&mirrored, Vec3::new(-3.0, 0.0, 0.0), 1.0, "mirrored sphere");
    assert_winding(&mirrored, "mirrored sphere");
    // An ellipsoid's normals are the gradient of its implicit function.
    let s = Vec3::new(2.0, 1.0, 0.5);
    let ellipsoid = sphere(Vec3::ZERO, 1.0, 16, 8)
        .unwrap()
        .transformed(Mat4::from_scale(s));
    for (p, n) in ellipsoid.positions.iter().zip(&ellipsoid.normals) {
        let gradient = (v(*p) / (s * s)).normalize();
        assert_close(gradient, v(*n), 1e-4, "ellipsoid normal");
    }
    assert!(a
        .transformed(Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0)))
        .validate()
        .is_err());

    let mut broken = a.clone();
    broken.indices.pop();
    assert!(invalid_input(broken.validate().unwrap_err())
        .1
        .contains("multiple of 3"));
    let mut broken = a.clone();
    broken.indices[5] = 1000;
    assert!(invalid_input(broken.validate().unwrap_err())
        .1
        .contains("1000"));
    let mut broken = a.clone();
    broken.positions[2][1] = f32::NAN;
    assert!(invalid_input(broken.validate().unwrap_err())
        .1
        .contains("finite"));
    let mut broken = a.clone();
    broken.normals[3] = [0.0, 2.0, 0.0];
    assert!(invalid_input(broken.validate().unwrap_err())
        .1
        .contains("unit length"));
    let mut broken = a;
    broken.normals.pop();
    assert!(invalid_input(broken.validate().unwrap_err())
        .1
        .contains("normals"));
}

fn check_scene(scene: &Scene) {
    let name = &scene.name;
    scene.mesh.validate().unwrap();
    assert!(scene.mesh.triangle_count() > 0, "{name}");
    assert_unit_normals(&scene.mesh, name);
    assert_winding(&scene.mesh, name);
    // Parts tile the mesh in order.
    let mut next = 0;
    for part in &scene.parts {
        assert_eq!(part.triangles.start, next, "{name}: {part:?}");
        assert!(
            part.triangles.end > part.triangles.start,
            "{name}: {part:?}"
        );
        next = part.triangles.end;
    }
    assert_eq!(next, scene.mesh.triangle_count(), "{name}");
    for part in &scene.parts {
        match part.shape {
            Shape::Box { center, .. } | Shape::Sphere { center, .. } => {
                assert_normals_face(&part_mesh(scene, part), center, 1.0, name)
            }
            Shape::InwardBox { center, .. } => {
                assert_normals_face(&part_mesh(scene, part), center, -1.0, name)
            }
            _ => {}
        }
    }
    let cam = scene.camera;
    let (lo, hi) = scene.mesh.bounds().unwrap();
    assert_eq!(
        (cam.fov_y_degrees, cam.near, cam.far),
        (60.0, 0.1, 100.0),
        "{name}"
    );
    assert!(
        cam.eye.y > cam.target.y,
        "{name}: the camera should look down"
    );
    assert!(
        cam.target.cmpge(lo).all() && cam.target.cmple(hi).all(),
        "{name}: target outside"
    );
    assert!(
        lo.abs().max(hi.abs()).max_element() <= 5.0,
        "{name}: beyond ±5: {lo}..{hi}"
    );
    assert_eq!(lo.y, 0.0, "{name}: ground at y = 0");
}

/// The part's triangles alone, one vertex per corner.
fn part_mesh(scene: &Scene, part: &Part) -> Mesh {
    let mesh = &scene.mesh;
    let mut out = Mesh::new();
    for &i in &mesh.indices[part.triangles.start * 3..part.triangles.end * 3] {
        out.positions.push(mesh.positions[i as usize]);
        out.normals.push(mesh.normals[i as usize]);
        out.indices.push(out.indices.len() as u32);
    }
    out
}

#[test]
fn builtin_scenes_are_as_designed() {
    for name in BUILTIN {
        let scene = scene::builtin(name).unwrap();
        assert_eq!(scene.name, name);
        check_scene(&scene);
    }
    let room = scene::builtin("room").unwrap();
    assert_eq!(
        room.mesh.bounds().unwrap(),
        (Vec3::new(-4.0, 0.0, -4.0), Vec3::new(4.0, 3.0, 4.0))
    );
    let count = |f: fn(&Shape) -> bool| room.parts.iter().filter(|p| f(&p.shape)).count();
    assert!(count(|s| matches!(s, Shape::Box { .. })) >= 5);
    assert!(count(|s| matches!(s, Shape::Sphere { .. })) >= 3);
    assert_eq!(count(|s| matches!(s, Shape::InwardBox { .. })), 1);
    // Some sphere rests on a box: its bottom touches a box's top.
    let on_box = room.parts.iter().any(|s| match s.shape {
        Shape::Sphere { center, radius } => room.parts.iter().any(|b| match b.shape {
            Shape::Box {
                center: bc,
                half_extents: h,
            } => {
                ((bc.y + h.y) - (center.y - radius)).abs() < 1e-5
                    && (center.x - bc.x).abs() < h.x
                    && (center.z - bc.z).abs() < h.z
            }
            _ => false,
        }),
        _ => false,
    });
    assert!(on_box, "room: no sphere resting on a box");

    let spheres = scene::builtin("spheres").unwrap();
    let (lo, hi) = spheres.mesh.bounds().unwrap();
    assert_close(lo, Vec3::new(-5.0, 0.0, -5.0), 1e-6, "spheres bounds");
    assert_close(hi, Vec3::new(5.0, 3.0, 5.0), 1e-5, "spheres bounds");
    let balls: Vec<(Vec3, f32)> = spheres
        .parts
        .iter()
        .filter_map(|p| match p.shape {
            Shape::Sphere { center, radius } => Some((center, radius)),
            _ => None,
        })
        .collect();
    let mut radii: Vec<f32> = balls.iter().map(|b| b.1).collect();
    radii.sort_by(f32::total_cmp);
    radii.dedup();
    assert!(radii.len() >= 4, "spheres: radii {radii:?}");
    let mut touching = 0;
    for (i, a) in balls.iter().enumerate() {
        assert!(
            (a.0.y - a.1).abs() < 1e-6,
            "spheres: {a:?} does not rest on the ground"
        );
        for b in &balls[i + 1..] {
            let gap = a.0.distance(b.0) - a.1 - b.1;
            assert!(gap > -1e-4, "spheres: {a:?} and {b:?} intersect");
            touching += usize::from(gap < 1e-4);
        }
    }
    assert!(touching >= 2, "spheres: only {touching} touching pairs");
}

#[test]
fn room_has_a_staircase() {
    let room = scene::builtin("room").unwrap();
    let part = room
        .parts
        .iter()
        .find(|p| matches!(p.shape, Shape::Staircase { .. }))
        .expect("the room has a staircase part");
    // From the triangles alone: upward faces at evenly increasing heights,
    // each further along the same horizontal direction.
    let mut tops: Vec<(f32, Vec3)> = Vec::new();
    for t in part.triangles.clone() {
        let tri = &room.mesh.indices[t * 3..t * 3 + 3];
        let [a, b, c] = [0, 1, 2].map(|k| v(room.mesh.positions[tri[k] as usize]));
        if v(room.mesh.normals[tri[0] as usize]).y > 0.99 {
            tops.push((a.y, (a + b + c) / 3.0));
        }
    }
    tops.sort_by(|a, b| a.0.total_cmp(&b.0));
    tops.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-5);
    assert!(tops.len() >= 4, "staircase step tops: {tops:?}");
    let rise = tops[1].0 - tops[0].0;
    for pair in tops.windows(2) {
        assert!(
            (pair[1].0 - pair[0].0 - rise).abs() < 1e-4,
            "uneven steps: {tops:?}"
        );
        assert!(pair[1].1.z < pair[0].1.z, "steps do not advance: {tops:?}");
    }
}

#[test]
fn load_dispatches_and_unknown_names_list_the_known_ones() {
    assert_eq!(
        scene::load("spheres", ObjOptions::default()).unwrap().name,
        "spheres"
    );
    let (what, problem) = invalid_input(scene::builtin("kitchen").unwrap_err());
    assert_eq!(what, "scene name");
    for name in BUILTIN {
        assert!(problem.contains(name), "{problem}");
    }
    match scene::load("/nonexistent/vkao/Missing.OBJ", ObjOptions::default()) {
        Err(Error::Io { path, .. }) => assert_eq!(path, Path::new("/nonexistent/vkao/Missing.OBJ")),
        other => panic!("expected an Io error, got {other:?}"),
    }
    assert_eq!("z".parse::<UpAxis>().unwrap(), UpAxis::Z);
    assert!("x".parse::<UpAxis>().is_err());
}

/// A scratch directory for this test binary; removed by `Drop`.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("vkao-scene-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, contents).unwrap();
        path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// An axis-aligned box as OBJ text: 8 shared vertices, 6 quads.
fn box_obj(lo: Vec3, hi: Vec3) -> String {
    let mut s = String::from("# box\nmtllib none.mtl\no box\n");
    for i in 0..8 {
        let p = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    s += "vt 0 0\nusemtl none\n";
    // Outward counter-clockwise quads of the cube with corner i = xyz bits.
    for f in [
        "1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6",
    ] {
        s += &format!("f {f}\n");
    }
    s
}

fn load_err(path: &Path) -> String {
    let err = scene::load_obj(path, ObjOptions::default()).unwrap_err();
    let text = err.to_string();
    // Shown with --nocapture, to read what a user would see.
    eprintln!("{text}");
    assert!(
        text.contains(&path.display().to_string()),
        "error does not name the file: {text}"
    );
    text
}

#[test]
fn broken_obj_files_are_errors() {
    let dir = TempDir::new("broken");
    let good = box_obj(Vec3::ZERO, Vec3::ONE);

    match scene::load_obj(&dir.0.join("missing.obj"), ObjOptions::default()) {
        Err(Error::Io { path, .. }) => assert_eq!(path, dir.0.join("missing.obj")),
        other => panic!("expected an Io error, got {other:?}"),
    }

    for (name, contents) in [
        ("empty.obj", String::new()),
        ("comments.obj", "# nothing\n\n".to_owned()),
        (
            "points.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\np 1 2 3\nl 1 2 3\n".to_owned(),
        ),
    ] {
        let err = load_err(&dir.write(name, contents));
        assert!(err.contains("contains no faces"), "{name}: {err}");
    }

    // Cut in the middle of a vertex line: tobj's error, with the path.
    let cut = good.find("v 1 0 0").unwrap() + 4;
    let err = load_err(&dir.write("truncated.obj", &good[..cut]));
    assert!(err.contains("position parse error"), "{err}");
    // Cut in the middle of a face line.
    let cut = good.rfind("f ").unwrap() + 5;
    let err = load_err(&dir.write("truncated-face.obj", &good[..cut]));
    assert!(err.contains("truncated"), "{err}");
    let err = load_err(&dir.write("malformed.obj", good.replace("f 1 3 4 2", "f 1 3 x 2")));
    assert!(err.contains("face parse error"), "{err}");

    let mut bytes = good.clone().into_bytes();
    bytes.extend_from_slice(b"# caf\xe9 \xff\xfe\n");
    let err = load_err(&dir.write("latin1.obj", bytes));
    assert!(err.contains("UTF-8") && err.contains("line 20"), "{err}");

    for (name, face, expect) in [
        ("huge.obj", "f 1 2 99999999999999999999999", "too large"),
        (
            "huge-negative.obj",
            "f 1 2 -99999999999999999999999",
            "too large",
        ),
        ("beyond.obj", "f 1 2 4000000000", "4000000000"),
        ("relative.obj", "f -1 -2 -9", "relative"),
        ("zero.obj", "f 0 1 2", "start at 1"),
        ("normal-index.obj", "f 1//1 2//1 3//1", "normal index"),
        (
            "texcoord-index.obj",
            "f 1/5 2/1 3/1",
            "texture coordinate index",
        ),
        ("isize-min.obj", "f 1 2 -9223372036854775808", "relative"),
    ] {
        let text = good.replace("f 1 3 4 2", face);
        let err = load_err(&dir.write(name, text));
        assert!(
            err.contains(expect) && err.contains("line 14"),
            "{name}: {err}"
        );
    }

    for (name, vertex) in [
        ("nan.obj", "v nan 0 0"),
        ("inf.obj", "v 0 -inf 0"),
        ("NaN2.obj", "v 0 0 NaN"),
    ] {
        let err = load_err(&dir.write(name, good.replacen("v 0 0 0", vertex, 1)));
        assert!(
            err.contains("finite") && err.contains("line 4"),
            "{name}: {err}"
        );
    }
    // A w component so small the division overflows.
    let err = load_err(&dir.write("w.obj", good.replacen("v 0 0 0", "v 1 1 1 1e-45", 1)));
    assert!(err.contains("finite"), "{err}");
    let err = load_err(&dir.write(
        "degenerate.obj",
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n",
    ));
    assert!(err.contains("non-zero area"), "{err}");
}

fn object_bounds(scene: &Scene) -> (Vec3, Vec3) {
    let part = scene
        .parts
        .iter()
        .find(|p| p.shape == Shape::Triangles)
        .unwrap();
    scene.mesh.triangle_bounds(part.triangles.clone()).unwrap()
}

fn assert_normalised(scene: &Scene, what: &str) {
    scene.mesh.validate().unwrap();
    let (lo, hi) = object_bounds(scene);
    let size = hi - lo;
    assert!(lo.y.abs() <= 1e-4, "{what}: min y {}", lo.y);
    assert!(
        (size.max_element() - 2.0).abs() <= 1e-4,
        "{what}: extent {size}"
    );
    assert!(
        (lo.x + hi.x).abs() <= 1e-4 && (lo.z + hi.z).abs() <= 1e-4,
        "{what}: not centred"
    );
    assert!(
        scene
            .parts
            .iter()
            .any(|p| matches!(p.shape, Shape::Plane { center_y, .. } if center_y == 0.0)),
        "{what}: no ground plane"
    );
    let cam = scene.camera;
    assert_close(cam.target, (lo + hi) * 0.5, 1e-4, what);
    assert!(cam.eye.y > cam.target.y && cam.eye.distance(cam.target) > size.length() / 2.0);
}

#[test]
fn obj_normalisation_and_as_is() {
    let dir = TempDir::new("normalise");
    let (lo, hi) = (Vec3::new(10.0, 5.0, -3.0), Vec3::new(14.0, 6.0, -1.0));
    let path = dir.write("offset-box.obj", box_obj(lo, hi));

    let normalised = scene::load_obj(&path, ObjOptions::default()).unwrap();
    assert_eq!(normalised.name, "offset-box");
    assert_normalised(&normalised, "box");
    let (nlo, nhi) = object_bounds(&normalised);
    assert_close(nhi - nlo, Vec3::new(2.0, 0.5, 1.0), 1e-5, "box proportions");
    // Flat normals on a box: one per triangle corner, axis-aligned, outward.
    assert_eq!(normalised.parts[0].triangles.len(), 12);
    assert_winding(&normalised.mesh, "normalised box");
    assert_normals_face(
        &part_mesh(&normalised, &normalised.parts[0]),
        Vec3::new(0.0, 0.25, 0.0),
        1.0,
        "normalised box",
    );

    let as_is = scene::load_obj(
        &path,
        ObjOptions {
            as_is: true,
            ..Default::default()
        },
    )
    .unwrap();
    as_is.mesh.validate().unwrap();
    assert_eq!(as_is.parts.len(), 1, "as_is adds no ground");
    assert_eq!(as_is.mesh.bounds().unwrap(), (lo, hi));
    let cam = as_is.camera;
    assert_close(cam.target, (lo + hi) * 0.5, 1e-5, "as_is target");
    assert!(cam.near > 0.0 && cam.far > cam.eye.distance(cam.target) + 3.0);

    // A box tall along z becomes tall along y.
    let tall = dir.write("z-up.obj", box_obj(Vec3::ZERO, Vec3::new(1.0, 1.0, 4.0)));
    let z_up = scene::load_obj(
        &tall,
        ObjOptions {
            up: UpAxis::Z,
            ..Default::default()
        },
    )
    .unwrap();
    assert_normalised(&z_up, "z-up box");
    let (zlo, zhi) = object_bounds(&z_up);
    assert_close(
        zhi - zlo,
        Vec3::new(0.5, 2.0, 0.5),
        1e-5,
        "z-up proportions",
    );

    // File normals are kept when every vertex has one, and one zero-area
    // triangle is dropped.
    let smooth = "v 0 0 0\nv 1 0 0\nv 0 0 -1\nv 2 0 0\nvn 0 2 0\nvn 0.6 0.8 0\n\
                  f 1//1 2//2 3//1\nf 1//1 2//2 4//1\n";
    let s = scene::load_obj(
        &dir.write("smooth.obj", smooth),
        ObjOptions {
            as_is: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.mesh.triangle_count(), 1);
    for expected in [Vec3::new(0.6, 0.8, 0.0), Vec3::Y] {
        assert!(
            s.mesh
                .normals
                .iter()
                .any(|&n| (v(n) - expected).length() < 1e-6),
            "file normal {expected} missing from {:?}",
            s.mesh.normals
        );
    }
    // One vertex without a normal: flat normals everywhere.
    let partial = smooth.replace("f 1//1 2//2 3//1", "f 1//1 2 3//1");
    let p = scene::load_obj(
        &dir.write("partial.obj", partial),
        ObjOptions {
            as_is: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        p.mesh.normals.iter().all(|n| *n == [0.0, 1.0, 0.0]),
        "{:?}",
        p.mesh.normals
    );
}

#[test]
fn real_meshes_load_and_normalise() {
    let Some(dir) = std::env::var_os("VKAO_SCENES") else {
        eprintln!("SKIPPED real_meshes_load_and_normalise: set VKAO_SCENES to the test-mesh directory (e.g. ../shared/scenes) to run it");
        return;
    };
    // Face counts of the files; dropping zero-area triangles may remove a
    // few, so the loaded count must be within 1% below.
    for (file, faces) in [
        ("stanford-bunny.obj", 69_451usize),
        ("spot.obj", 5_856),
        ("fandisk.obj", 12_946),
        ("teapot.obj", 6_320),
    ] {
        let path = Path::new(&dir).join(file);
        let scene =
            scene::load_obj(&path, ObjOptions::default()).unwrap_or_else(|e| panic!("{file}: {e}"));
        let loaded = scene.parts[0].triangles.len();
        assert!(
            loaded <= faces && loaded * 100 >= faces * 99,
            "{file}: {loaded} triangles, expected {faces} less at most 1% degenerate ones"
        );
        assert_normalised(&scene, file);
        assert_unit_normals(&scene.mesh, file);
        eprintln!("{file}: {loaded} of {faces} faces kept");
    }
}

#[test]
fn framing_fits_the_box_and_rejects_nonsense() {
    let (lo, hi) = (Vec3::new(-10.0, 0.0, -4.0), Vec3::new(30.0, 20.0, 4.0));
    let cam = vkao::scene::SceneCamera::framing(lo, hi).unwrap();
    let radius = (hi - lo).length() / 2.0;
    let distance = cam.eye.distance(cam.target);
    assert_close(cam.target, (lo + hi) / 2.0, 1e-5, "framing target");
    // The bounding sphere fits the vertical field of view and the depth range.
    assert!(radius / distance <= (cam.fov_y_degrees.to_radians() / 2.0).sin());
    assert!(cam.near > 0.0 && cam.near <= distance - radius && cam.far >= distance + radius);
    for (lo, hi) in [
        (Vec3::ONE, Vec3::ZERO),
        (Vec3::NAN, Vec3::ONE),
        (Vec3::ZERO, Vec3::INFINITY),
    ] {
        assert!(vkao::scene::SceneCamera::framing(lo, hi).is_err());
    }
}

/// The unit box of `box_obj` with every 1 in its vertex lines written as
/// `one`, so the file can hold sizes f32 cannot (1e-50).
fn box_obj_of_size(one: &str) -> String {
    box_obj(Vec3::ZERO, Vec3::ONE)
        .lines()
        .map(|l| {
            if l.starts_with("v ") {
                l.split(' ')
                    .map(|w| if w == "1" { one } else { w })
                    .collect::<Vec<_>>()
                    .join(" ")
            } else {
                l.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn huge_and_tiny_meshes_normalise_with_unit_normals() {
    let dir = TempDir::new("scales");
    let mut files: Vec<(String, String)> = ["1e12", "1e-10", "1e-37", "3e38"]
        .iter()
        .map(|one| (format!("box-{one}.obj"), box_obj_of_size(one)))
        .collect();
    // Spans 6e38, more than f32 holds, though every coordinate fits.
    files.push((
        "box-across-f32.obj".into(),
        box_obj(Vec3::splat(-3e38), Vec3::splat(3e38)),
    ));
    for (name, text) in files {
        let scene = scene::load_obj(&dir.write(&name, text), ObjOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_normalised(&scene, &name);
        assert_unit_normals(&scene.mesh, &name);
        let (lo, hi) = object_bounds(&scene);
        assert_close(hi - lo, Vec3::splat(2.0), 1e-5, &name);
        let object = part_mesh(&scene, &scene.parts[0]);
        assert_normals_face(&object, Vec3::Y, 1.0, &name);
        assert_winding(&object, &name);
    }

    // A transform by a tiny or huge scale squares it in the cofactor; the
    // normals must still come out unit length and unchanged.
    let unit = box_mesh(Vec3::ZERO, Vec3::ONE).unwrap();
    for scale in [1e-12f32, 1e-20, 1e12, 1e18] {
        let moved = unit.transformed(Mat4::from_scale(Vec3::splat(scale)));
        moved
            .validate()
            .unwrap_or_else(|e| panic!("scale {scale}: {e}"));
        for (a, b) in moved.normals.iter().zip(&unit.normals) {
            assert_close(v(*a), v(*b), 1e-6, &format!("scale {scale}"));
        }
    }
}

#[test]
fn meshes_below_f32s_normal_range_are_refused_as_too_small() {
    let dir = TempDir::new("underflow");
    // 1e-40 is subnormal in f32 (about 16 bits left), 1e-50 rounds to 0:
    // either way the file's shape is gone once read as f32.
    for one in ["1e-40", "1e-50"] {
        let path = dir.write(&format!("box-{one}.obj"), box_obj_of_size(one));
        for as_is in [false, true] {
            let options = ObjOptions {
                as_is,
                ..Default::default()
            };
            let (_, problem) = invalid_input(scene::load_obj(&path, options).unwrap_err());
            assert!(
                problem.contains("too small to represent")
                    && problem.contains("underflows f32")
                    && problem.contains("larger units")
                    && problem.contains(&path.display().to_string()),
                "{one}, as_is {as_is}: {problem}"
            );
        }
    }
}

#[test]
fn as_is_meshes_of_any_representable_size_get_a_camera() {
    let dir = TempDir::new("as-is-sizes");
    for one in ["1e-10", "1e-30", "1e12"] {
        let path = dir.write(&format!("box-{one}.obj"), box_obj_of_size(one));
        let scene = scene::load_obj(
            &path,
            ObjOptions {
                as_is: true,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{one}: {e}"));
        let size: f64 = one.parse().unwrap();
        let cam = scene.camera;
        // In f64: f32 squares a 1e-30 distance to 0.
        let distance = cam.eye.as_dvec3().distance(cam.target.as_dvec3());
        let radius = 3f64.sqrt() / 2.0 * size;
        assert_close(
            cam.target,
            Vec3::splat(size as f32 / 2.0),
            size as f32 * 1e-5,
            one,
        );
        let (near, far) = (f64::from(cam.near), f64::from(cam.far));
        assert!(
            distance > radius * 1.5 && near > 0.0 && near <= (distance - radius) * (1.0 + 1e-5),
            "{one}: {cam:?}"
        );
        assert!(far >= distance + radius, "{one}: {cam:?}");
    }

    let framing = vkao::scene::SceneCamera::framing;
    // f32 squares a side of 1e30 past its range; the camera must still be
    // finite and frame the box.
    let huge = framing(Vec3::splat(-1e30), Vec3::splat(1e30)).unwrap();
    assert!(huge.eye.is_finite() && huge.far.is_finite() && huge.near > 0.0);
    assert!(huge.eye.distance(huge.target) > 1.7e30);
    // A micrometre box a kilometre out: f32 has no point near it other
    // than its centre to put the eye at.
    let (_, problem) =
        invalid_input(framing(Vec3::splat(1000.0), Vec3::splat(1000.0 + 1e-6)).unwrap_err());
    assert!(problem.contains("too small"), "{problem}");
    let (_, problem) = invalid_input(framing(Vec3::splat(-3e38), Vec3::splat(3e38)).unwrap_err());
    assert!(problem.contains("too large"), "{problem}");
}

/// An OBJ file: a 400×400 ground quad at y = 0 and boxes around the origin,
/// one 3 tall so an eye at y = 2.2 is inside the scene's bounds.
fn large_ground_obj() -> String {
    let mut s = String::from("v -200 0 -200\nv 200 0 -200\nv 200 0 200\nv -200 0 200\nf 1 4 3 2\n");
    for (x, z, h) in [
        (-1.5f32, 0.0f32, 1.0f32),
        (0.0, 0.0, 1.0),
        (1.5, 0.0, 1.0),
        (0.0, 3.0, 3.0),
    ] {
        let body = box_obj(
            Vec3::new(x - 0.5, 0.0, z - 0.5),
            Vec3::new(x + 0.5, h, z + 0.5),
        );
        let base = s.lines().filter(|l| l.starts_with("v ")).count();
        for line in body.lines() {
            if line.starts_with("v ") {
                s += line;
                s.push('\n');
            } else if let Some(face) = line.strip_prefix("f ") {
                let face: Vec<String> = face
                    .split(' ')
                    .map(|i| (i.parse::<usize>().unwrap() + base).to_string())
                    .collect();
                s += &format!("f {}\n", face.join(" "));
            }
        }
    }
    s
}

#[test]
fn clip_planes_hold_a_large_scene_seen_from_inside() {
    let dir = TempDir::new("clip");
    let scene = scene::load_obj(
        &dir.write("ground.obj", large_ground_obj()),
        ObjOptions {
            as_is: true,
            ..Default::default()
        },
    )
    .unwrap();
    let eye = Vec3::new(0.0, 2.2, -4.0);
    let (fov, aspect) = (60.0f32, 1.5f32);
    let (near, far) = scene.clip_planes(eye, fov, aspect).unwrap();
    // The default planes frame the whole 400-unit ground from afar: near is
    // hundreds of units, beyond every box.
    assert!(scene.camera.near > 300.0, "{:?}", scene.camera);
    let farthest = scene
        .mesh
        .positions
        .iter()
        .map(|&p| v(p).distance(eye))
        .fold(0.0f32, f32::max);
    // Nearest geometry is 2.2 below; the eye is inside the bounds, so near
    // falls back to far / 1e5.
    assert!(
        far >= farthest && far <= farthest * 1.02,
        "far {far}, farthest {farthest}"
    );
    assert!(
        near > 0.0 && near <= 0.5 && near >= far * 0.99e-5,
        "near {near}"
    );

    // Outside the bounds, near comes from the distance to them.
    let (near, far) = scene
        .clip_planes(Vec3::new(0.0, 10.0, 0.0), fov, aspect)
        .unwrap();
    let tan_y = (fov.to_radians() / 2.0).tan();
    let corner_cos = 1.0 / (1.0 + tan_y * tan_y * (1.0 + aspect * aspect)).sqrt();
    assert!(
        near <= 7.0 * corner_cos && near >= 7.0 * corner_cos * 0.98,
        "near {near} for a box 7 below"
    );
    assert!(far > 280.0);
    assert_eq!(scene.clip_planes(Vec3::NAN, fov, aspect), None);

    // Inside the room's walls, near is the distance to the nearest wall.
    let room = scene::builtin("room").unwrap();
    let (near, _) = room.clip_planes(room.camera.eye, 60.0, 1.5).unwrap();
    assert!(near > 0.01, "room near {near}");
}
