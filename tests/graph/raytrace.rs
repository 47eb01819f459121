//! The ground-truth ray tracer against closed-form AO: an infinite plane
//! (1), the foot of a wall (1/2), the inside corner of a box (1/4), and the
//! bottom of V-grooves of known opening (sin of the half-angle), within the
//! Monte-Carlo error; deterministic for a seed whatever the thread count.

use glam::{Mat4, Vec3};
use vkao::reference::raytrace::{trace_image, visibility, Bvh, Falloff, TraceSettings};
use vkao::scene::Mesh;

fn scene(parts: &[Mesh]) -> Bvh {
    let mut m = Mesh::new();
    for p in parts {
        m.append(p);
    }
    Bvh::new(&m)
}

fn settings(samples: u32) -> TraceSettings {
    TraceSettings {
        samples,
        radius: f32::INFINITY,
        seed: 7,
        threads: 1,
        falloff: vkao::ao::Falloff::Quadratic,
    }
}

/// 4 standard deviations of a mean of `n` samples with values in [0, 1].
fn tolerance(v: f32, n: u32) -> f32 {
    4.0 * (v * (1.0 - v)).max(0.01).sqrt() / (n as f32).sqrt()
}

const BIG: f32 = 1.0e4;

#[test]
fn an_infinite_plane_is_unoccluded() {
    let bvh = scene(&[Mesh::quad(Vec3::ZERO, Vec3::X, -Vec3::Z, BIG)]);
    assert_eq!(
        visibility(&bvh, Vec3::ZERO, Vec3::Y, &settings(4000), 1),
        1.0
    );
}

#[test]
fn the_foot_of_a_wall_sees_half_and_a_box_corner_a_quarter() {
    let n = 40_000;
    let floor = Mesh::quad(Vec3::ZERO, Vec3::X, -Vec3::Z, BIG);
    let wall_x = Mesh::quad(Vec3::new(0.0, BIG, 0.0), Vec3::Z, Vec3::Y, BIG); // the plane x = 0
    let wall_z = Mesh::quad(Vec3::new(0.0, BIG, 0.0), Vec3::X, Vec3::Y, BIG); // the plane z = 0
    let p = Vec3::new(-1e-3, 0.0, -1e-3);
    let v = visibility(
        &scene(&[floor.clone(), wall_x.clone()]),
        p,
        Vec3::Y,
        &settings(n),
        3,
    );
    assert!((v - 0.5).abs() < tolerance(0.5, n), "wall foot: {v}");
    let v = visibility(
        &scene(&[floor, wall_x, wall_z]),
        p,
        Vec3::Y,
        &settings(n),
        5,
    );
    assert!((v - 0.25).abs() < tolerance(0.25, n), "box corner: {v}");
}

#[test]
fn the_bottom_of_a_groove_sees_the_sine_of_its_half_angle() {
    let n = 40_000;
    for half_angle_deg in [30.0f32, 45.0, 60.0] {
        let beta = half_angle_deg.to_radians();
        // Two half-planes from the groove's apex line (the z axis), each at
        // `beta` from the vertical, opening upwards.
        let side = |s: f32| {
            let dir = Vec3::new(s * beta.sin(), beta.cos(), 0.0);
            Mesh::quad(dir * BIG, dir, Vec3::Z, BIG)
        };
        let bvh = scene(&[side(1.0), side(-1.0)]);
        let v = visibility(&bvh, Vec3::new(0.0, 1e-3, 0.0), Vec3::Y, &settings(n), 11);
        let want = beta.sin();
        assert!(
            (v - want).abs() < tolerance(want, n),
            "groove half-angle {half_angle_deg}°: {v} vs {want}"
        );
    }
}

#[test]
fn occluders_beyond_the_radius_do_not_count_and_near_ones_fade() {
    let floor = Mesh::quad(Vec3::ZERO, Vec3::X, -Vec3::Z, BIG);
    let wall = Mesh::quad(Vec3::new(5.0, BIG, 0.0), Vec3::Z, Vec3::Y, BIG); // x = 5
    let bvh = scene(&[floor, wall]);
    let s = TraceSettings {
        radius: 2.0,
        ..settings(20_000)
    };
    assert_eq!(visibility(&bvh, Vec3::ZERO, Vec3::Y, &s, 1), 1.0);
    // Right at the wall's foot every hit is near: close to the radius-free 1/2, but above it.
    let v = visibility(&bvh, Vec3::new(4.999, 0.0, 0.0), Vec3::Y, &s, 2);
    assert!(v > 0.5 && v < 0.75, "{v}");
}

#[test]
fn images_are_deterministic_for_a_seed_across_thread_counts() {
    let room = vkao::scene::builtin("room").unwrap();
    let bvh = Bvh::new(&room.mesh);
    let mut proj = Mat4::perspective_rh(1.0, 1.5, 100.0, 0.1);
    proj.y_axis.y = -proj.y_axis.y;
    let camera = vkao::ao::Camera::from_projection(proj)
        .unwrap()
        .with_view(Mat4::look_at_rh(
            room.camera.eye,
            room.camera.target,
            Vec3::Y,
        ))
        .unwrap();
    let s = TraceSettings {
        samples: 16,
        radius: 1.0,
        seed: 3,
        threads: 1,
        falloff: vkao::ao::Falloff::Quadratic,
    };
    let a = trace_image(&bvh, &camera, 24, 16, &s);
    let b = trace_image(&bvh, &camera, 24, 16, &TraceSettings { threads: 2, ..s });
    assert_eq!(a, b);
    let c = trace_image(&bvh, &camera, 24, 16, &TraceSettings { seed: 4, ..s });
    assert_ne!(a, c);
    assert!(
        a.iter().all(|p| p.depth.is_finite()),
        "a closed room has no sky"
    );
    assert!(
        a.iter().any(|p| p.visibility < 0.9),
        "a room's creases are occluded"
    );
}

/// The hard cutoff (a ray of length R, XeGTAO's reference) counts every hit
/// within R fully: with the same samples it is never lighter than the
/// quadratic falloff, equal to it with no radius, and at a wall's foot it
/// is the radius-free 1/2 for every hit lies within R.
#[test]
fn the_hard_cutoff_counts_every_hit_within_the_radius() {
    let floor = Mesh::quad(Vec3::ZERO, Vec3::X, -Vec3::Z, BIG);
    let wall = Mesh::quad(Vec3::new(5.0, BIG, 0.0), Vec3::Z, Vec3::Y, BIG); // x = 5
    let bvh = scene(&[floor, wall]);
    let quadratic = TraceSettings {
        radius: 2.0,
        ..settings(20_000)
    };
    let hard = TraceSettings {
        falloff: Falloff::Hard,
        ..quadratic
    };
    for (x, seed) in [(4.999, 2), (4.5, 3), (3.5, 4), (2.0, 5)] {
        let p = Vec3::new(x, 0.0, 0.0);
        let (q, h) = (
            visibility(&bvh, p, Vec3::Y, &quadratic, seed),
            visibility(&bvh, p, Vec3::Y, &hard, seed),
        );
        assert!(h <= q, "x = {x}: hard {h} above quadratic {q}");
    }
    // At the foot, the wall's half of the hemisphere lies within R, bar
    // grazing rays: the hard cutoff gives the radius-free 1/2.
    let foot = visibility(&bvh, Vec3::new(4.999, 0.0, 0.0), Vec3::Y, &hard, 2);
    assert!((foot - 0.5).abs() < 0.02, "{foot}");
    // Beyond the radius the wall does not count in either definition.
    assert_eq!(visibility(&bvh, Vec3::ZERO, Vec3::Y, &hard, 1), 1.0);
    let infinite = TraceSettings {
        radius: f32::INFINITY,
        ..hard
    };
    let unbounded = TraceSettings {
        radius: f32::INFINITY,
        ..quadratic
    };
    let p = Vec3::new(4.0, 0.0, 0.0);
    assert_eq!(
        visibility(&bvh, p, Vec3::Y, &infinite, 6),
        visibility(&bvh, p, Vec3::Y, &unbounded, 6)
    );
    assert_eq!("hard".parse::<Falloff>().unwrap(), Falloff::Hard);
    assert!("soft".parse::<Falloff>().is_err());
}
