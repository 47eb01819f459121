//! Normal reconstruction against analytic normals, and the camera
//! conventions agreeing on depth and AO (CPU reference; the device tests
//! show the GPU matches the reference bit for bit).

use crate::common::*;
use glam::{Mat3, Mat4, Vec3, Vec4};
use vkao::ao::{Camera, SsaoQuality, SsaoSettings};
use vkao::reference::normals::{reconstruct_normals, DepthView, NormalQuality};

const W: u32 = 128;
const H: u32 = 96;

/// Mean angular error in degrees of rebuilt normals against the scene's
/// analytic ones, over the pixels `select` keeps.
fn mean_error(
    scene: &TestScene,
    camera: &Camera,
    quality: NormalQuality,
    select: impl Fn(u32, u32, &[f32]) -> bool,
) -> (f32, usize) {
    let (depth, world) = scene.render(camera, W, H);
    let view = DepthView {
        camera,
        depth: &depth,
        width: W,
        height: H,
    };
    let rebuilt = reconstruct_normals(&view, quality);
    let m = camera.normal_matrix();
    let (mut sum, mut n) = (0.0f64, 0usize);
    for y in 0..H {
        for x in 0..W {
            let i = (y * W + x) as usize;
            let (Some(r), true) = (rebuilt[i], world[i].length() > 0.0) else {
                continue;
            };
            if !select(x, y, &depth) {
                continue;
            }
            let truth = (m * world[i]).normalize();
            sum += f64::from(r.dot(truth).clamp(-1.0, 1.0).acos().to_degrees());
            n += 1;
        }
    }
    ((sum / n.max(1) as f64) as f32, n)
}

/// Pixels next to a depth discontinuity (an object edge) — where the three
/// qualities differ.
fn near_edge(x: u32, y: u32, depth: &[f32]) -> bool {
    let d = |x: i64, y: i64| {
        depth[(y.clamp(0, H as i64 - 1) as u32 * W + x.clamp(0, W as i64 - 1) as u32) as usize]
    };
    let c = d(x as i64, y as i64);
    [(-1, 0), (1, 0), (0, -1), (0, 1)]
        .iter()
        .any(|(dx, dy)| (d(x as i64 + dx, y as i64 + dy) - c).abs() > 2e-4)
}

#[test]
fn rebuilt_normals_track_analytic_ones_and_quality_helps_at_edges() {
    let camera = test_camera(W, H);
    // A plane only, a sphere on it, and a box edge (the floor meeting the wall).
    let plane = TestScene {
        spheres: vec![],
        wall_z: -50.0,
    };
    let sphere = TestScene {
        spheres: vec![(Vec3::new(0.0, 0.8, -0.5), 0.8)],
        wall_z: -50.0,
    };
    let edge = TestScene {
        spheres: vec![],
        wall_z: -1.0,
    };
    let mut rows = Vec::new();
    let mut edge_err = Vec::new();
    for q in [
        NormalQuality::Low,
        NormalQuality::Medium,
        NormalQuality::High,
    ] {
        let (plane_err, _) = mean_error(&plane, &camera, q, |_, _, _| true);
        let (sphere_all, _) = mean_error(&sphere, &camera, q, |_, _, _| true);
        let (box_all, _) = mean_error(&edge, &camera, q, |_, _, _| true);
        let (sphere_edges, n) = mean_error(&sphere, &camera, q, near_edge);
        assert!(n > 50, "too few edge pixels ({n})");
        rows.push(format!("{q:?}: plane {plane_err:.3}°, sphere {sphere_all:.3}° (edges {sphere_edges:.2}°), box edge {box_all:.3}°"));
        // Exact but for f32 rounding of far depths near the horizon.
        assert!(plane_err < 0.5, "{q:?}: plane {plane_err}°");
        assert!(sphere_all < 6.0, "{q:?}: sphere {sphere_all}°");
        edge_err.push((sphere_edges, box_all));
    }
    eprintln!("{}", rows.join("\n"));
    // Choosing the better side removes most of the error at silhouettes and creases.
    assert!(
        edge_err[1].0 < edge_err[0].0 * 0.5,
        "medium should beat low at edges: {edge_err:?}"
    );
    assert!(
        edge_err[2].0 <= edge_err[1].0 * 1.05,
        "high should not lose to medium at edges: {edge_err:?}"
    );
    assert!(
        edge_err[1].1 < edge_err[0].1 && edge_err[2].1 <= edge_err[1].1 * 1.05,
        "box edge: {edge_err:?}"
    );
}

/// The perspective conventions (the orthographic ones are a group of their own here).
fn conventions(aspect: f32) -> Vec<(&'static str, Mat4)> {
    let mut all = vkao::conformance::support::camera_conventions(aspect);
    all.retain(|(name, _)| !name.contains("orthographic"));
    all
}

#[test]
fn every_camera_convention_gives_the_same_depth_and_ao() {
    let scene = TestScene::new(5);
    let view = test_camera(W, H).view();
    let settings = {
        let mut s = SsaoSettings::preset(SsaoQuality::High);
        s.blur = vkao::ao::Blur::None;
        s
    };
    let noise = vkao::reference::ssao::NoiseTexture::from_rg8(64, &vkao::ao::blue_noise_rg8(64, 7));
    let mut results: Vec<(&str, Vec<f32>, Vec<f32>)> = Vec::new();
    let mut groups = vec![conventions(W as f32 / H as f32)];
    let flip = |mut p: Mat4| {
        p.y_axis.y = -p.y_axis.y;
        p
    };
    groups.push(vec![
        (
            "orthographic",
            flip(Mat4::orthographic_rh(-3.0, 3.0, -2.25, 2.25, 0.1, 60.0)),
        ),
        (
            "reversed orthographic",
            flip(Mat4::orthographic_rh(-3.0, 3.0, -2.25, 2.25, 60.0, 0.1)),
        ),
    ]);
    for group in groups {
        results.clear();
        for (name, proj) in group {
            let camera = Camera::from_projection(proj)
                .unwrap()
                .with_view(view)
                .unwrap();
            let (depth, _) = scene.render(&camera, W, H);
            let linear = vkao::reference::linearize_depth(&camera, &depth, W, H);
            let dv = DepthView {
                camera: &camera,
                depth: &depth,
                width: W,
                height: H,
            };
            let inputs = vkao::reference::ssao::SsaoInputs {
                view: dv,
                normals: None,
                noise: &noise,
                noise_offset: (0, 0),
            };
            let ao: Vec<f32> = vkao::reference::ssao::ssao(&inputs, &settings)
                .iter()
                .map(|t| t[0])
                .collect();
            results.push((name, linear, ao));
        }
        let (base_name, base_lin, base_ao) = &results[0];
        for (name, lin, ao) in &results[1..] {
            let mut worst = 0.0f32;
            for (a, b) in lin.iter().zip(base_lin) {
                if a.is_infinite() || b.is_infinite() {
                    assert_eq!(
                        a.is_infinite(),
                        b.is_infinite(),
                        "{name} vs {base_name}: sky differs"
                    );
                    continue;
                }
                worst = worst.max((a - b).abs() / b);
            }
            assert!(
                worst < 1e-3,
                "{name} vs {base_name}: linear depth differs by {worst} (relative)"
            );
            let mae = ao
                .iter()
                .zip(base_ao)
                .map(|(a, b)| (a - b).abs())
                .sum::<f32>()
                / ao.len() as f32;
            assert!(
                mae < 0.5 / 255.0,
                "{name} vs {base_name}: AO differs by {} /255 on average",
                mae * 255.0
            );
            let occluded = base_ao.iter().filter(|&&v| v > 0.1).count();
            assert!(
                occluded > 100,
                "the scene must have occlusion to compare ({occluded} pixels)"
            );
        }
    }
}

/// The point at view-space `p` through `camera`'s projection: NDC and depth.
fn to_ndc(camera: &Camera, p: Vec3) -> glam::Vec3 {
    let c = camera.projection() * p.extend(1.0);
    c.truncate() / c.w
}

#[test]
fn invertibility_does_not_depend_on_scale() {
    // A shadow-map style box 20000 units wide and deep: its determinant is
    // about 5e-13, yet it is as well conditioned as a unit box.
    for (what, p) in [
        (
            "ortho",
            Mat4::orthographic_rh(-1e4, 1e4, -1e4, 1e4, 0.0, 2e4),
        ),
        (
            "reversed ortho",
            Mat4::orthographic_rh(-1e4, 1e4, -1e4, 1e4, 2e4, 0.0),
        ),
        (
            "perspective in clip units of 1e-12",
            Mat4::perspective_rh(1.0, 1.5, 0.1, 60.0) * 1e-12,
        ),
    ] {
        let camera = Camera::from_projection(p).unwrap_or_else(|e| panic!("{what}: {e}"));
        for v in [
            Vec3::new(9000.0, -7000.0, -15000.0),
            Vec3::new(-3.0, 2.0, -1.0),
            Vec3::new(0.0, 0.0, -19999.0),
        ] {
            if what.starts_with("perspective") && v.z < -60.0 {
                continue;
            }
            let ndc = to_ndc(&camera, v);
            let back = camera.view_position(ndc.x, ndc.y, ndc.z);
            assert!(
                (back - v).length() <= 1e-4 * v.length(),
                "{what}: {v} -> {ndc} -> {back}"
            );
            let depth = camera.linear_depth(ndc.x, ndc.y, ndc.z);
            assert!(
                (depth + v.z).abs() <= 1e-4 * v.z.abs(),
                "{what}: depth {depth} for {v}"
            );
        }
    }
    let ortho =
        Camera::from_projection(Mat4::orthographic_rh(-1e4, 1e4, -1e4, 1e4, 0.0, 2e4)).unwrap();
    assert!(ortho.is_orthographic() && (ortho.far() - 2e4).abs() <= 1.0);

    // Views in other units, scaling view space or world space: from this
    // eye a 1e-4 scale has determinant 9.999999e-13.
    let look = Mat4::look_at_rh(Vec3::new(0.0, 2.2, -4.0), Vec3::ZERO, Vec3::Y);
    let perspective = Camera::from_projection(Mat4::perspective_rh(1.0, 1.5, 0.1, 60.0)).unwrap();
    // A translation does not make a view any less invertible.
    let far_away = Mat4::look_at_rh(Vec3::new(1e6, 2.0, 3.0), Vec3::new(1e6, 0.0, 0.0), Vec3::Y);
    perspective.with_view(far_away).unwrap();
    let rotation = Mat3::from_mat4(look);
    let normals = [
        Vec3::X,
        Vec3::Y,
        Vec3::Z,
        Vec3::new(1.0, -2.0, 3.0).normalize(),
    ];
    // At 1e-13 and 1e13 the upper 3×3's f32 determinant is 1e-39 (its
    // reciprocal infinite) and infinite (an all-zero f32 inverse); 2.5e-13
    // is just inside the range. The last two scale the axes unequally.
    let scales = [
        Vec3::splat(1e-4),
        Vec3::ONE,
        Vec3::splat(1e4),
        Vec3::splat(1e-13),
        Vec3::splat(2.5e-13),
        Vec3::splat(1e13),
        Vec3::new(1e-13, 4e-13, 2e-13),
        Vec3::new(1e13, 3e12, 1e12),
    ];
    for scale in scales {
        let s = Mat4::from_scale(scale);
        let inv = Mat3::from_diagonal(scale.recip());
        // The inverse transposes of S·R and R·S for a rotation R.
        for (what, view, normal_matrix) in [
            ("view", s * look, inv * rotation),
            ("world", look * s, rotation * inv),
        ] {
            let camera = perspective
                .with_view(view)
                .unwrap_or_else(|e| panic!("{what} scaled by {scale}: {e}"));
            // The normal matrix is defined up to a positive factor (every
            // consumer normalises what it maps); the directions must be
            // exact at every scale the view was accepted at.
            let m = camera.normal_matrix();
            assert!(m.is_finite(), "{what} scaled by {scale}: normal matrix {m}");
            for n in normals {
                let got = (m * n).normalize();
                let expected = (normal_matrix * n).normalize();
                assert!(
                    (got - expected).length() < 1e-5,
                    "{what} scaled by {scale}: {n} maps to {got}, not {expected}"
                );
            }
            // A point of the view's own size, so f32 can hold its image.
            let p = if what == "world" {
                Vec3::new(0.3, -1.2, 2.5) / scale
            } else {
                Vec3::new(0.3, -1.2, 2.5)
            };
            let back = camera
                .view_inverse()
                .transform_point3(view.transform_point3(p));
            assert!(
                (back - p).length() <= 1e-5 * p.length(),
                "{what} scaled by {scale}: {p} comes back as {back}"
            );
            if scale.cmpge(Vec3::splat(1e-4)).all() && scale.cmple(Vec3::splat(1e4)).all() {
                // Ordinary views keep exactly the f32 matrices they had
                // before these were stored, so images do not change.
                assert_eq!(m, Mat3::from_mat4(view).inverse().transpose());
                assert_eq!(camera.view_inverse(), view.inverse());
            }
        }
    }
    assert_eq!(perspective.normal_matrix(), Mat3::IDENTITY);
    assert_eq!(perspective.view_inverse(), Mat4::IDENTITY);
}

#[test]
fn singular_and_non_finite_matrices_are_still_refused() {
    let p = Mat4::perspective_rh(1.0, 1.5, 0.1, 60.0);
    let mut zero_row = p;
    zero_row.z_axis.z = 0.0;
    zero_row.w_axis.z = 0.0;
    // z row a multiple of the w row: rank 3 with no zero row or column.
    let mut dependent = p;
    dependent.z_axis.z = 2.0 * dependent.z_axis.w;
    dependent.w_axis.z = 2.0 * dependent.w_axis.w;
    // Rows (-2, 0.5) and (-1, 0.25 + 3e-7) in z and w: dependent but for
    // one part in a million, which no scaling of rows or columns hides.
    let mut nearly = p;
    nearly.z_axis.z = -2.0;
    nearly.w_axis.z = 0.5;
    nearly.z_axis.w = -1.0;
    nearly.w_axis.w = 0.25 + 3e-7;
    for (what, m) in [
        ("zero row", zero_row),
        ("dependent rows", dependent),
        ("nearly dependent rows", nearly),
        ("zero", Mat4::ZERO),
    ] {
        let msg = Camera::from_projection(m)
            .err()
            .unwrap_or_else(|| panic!("{what} accepted"))
            .to_string();
        assert!(msg.contains("not invertible"), "{what}: {msg}");
    }
    let mut nan = p;
    nan.z_axis.z = f32::NAN;
    let msg = Camera::from_projection(nan).unwrap_err().to_string();
    assert!(msg.contains("NaN"), "{msg}");

    let camera = Camera::from_projection(p).unwrap();
    let look = Mat4::look_at_rh(Vec3::new(3.0, 2.0, 5.0), Vec3::ZERO, Vec3::Y);
    for (what, view) in [
        (
            "flattened",
            Mat4::from_scale(Vec3::new(1.0, 1.0, 0.0)) * look,
        ),
        ("zero", Mat4::ZERO),
        ("NaN", look * f32::NAN),
        ("infinite", look * f32::INFINITY),
    ] {
        let msg = camera
            .with_view(view)
            .err()
            .unwrap_or_else(|| panic!("{what} view accepted"))
            .to_string();
        assert!(msg.contains("view matrix"), "{what}: {msg}");
    }
    // Views that are invertible, even well conditioned once rows and
    // columns are scaled, yet whose normal matrix f32 cannot hold.
    for (what, view, problem) in [
        // A permutation swapping z and w: its upper 3×3 has a zero column.
        (
            "projective",
            Mat4::from_cols(Vec4::X, Vec4::Y, Vec4::W, Vec4::Z) * look,
            "singular",
        ),
        // Its normal matrix maps one normal 1e20 times longer than the
        // others: no one factor brings both lengths' squares, which a
        // shader normalises by, inside f32's range.
        (
            "squashed",
            Mat4::from_scale(Vec3::new(1.0, 1.0, 1e-20)) * look,
            "underflow",
        ),
    ] {
        let msg = camera
            .with_view(view)
            .err()
            .unwrap_or_else(|| panic!("{what} view accepted"))
            .to_string();
        assert!(
            msg.contains("view matrix") && msg.contains("upper 3×3") && msg.contains(problem),
            "{what}: {msg}"
        );
    }
}
