use super::*;

fn depth_at(p: Mat4, dist: f32, forward: f32) -> f32 {
    let c = p * Vec4::new(0.0, 0.0, forward * dist, 1.0);
    c.z / c.w
}

#[test]
fn conventions_are_read_off_the_matrix() {
    let cases = [
        (
            Mat4::perspective_rh(1.0, 1.5, 0.1, 50.0),
            false,
            DepthConvention::Standard,
            false,
            -1.0,
        ),
        (
            Mat4::perspective_rh(1.0, 1.5, 50.0, 0.1),
            false,
            DepthConvention::ReversedZ,
            false,
            -1.0,
        ),
        (
            Mat4::perspective_infinite_rh(1.0, 1.5, 0.1),
            false,
            DepthConvention::Standard,
            true,
            -1.0,
        ),
        (
            Mat4::perspective_infinite_reverse_rh(1.0, 1.5, 0.1),
            false,
            DepthConvention::ReversedZ,
            true,
            -1.0,
        ),
        (
            Mat4::perspective_lh(1.0, 1.5, 0.1, 50.0),
            false,
            DepthConvention::Standard,
            false,
            1.0,
        ),
        (
            Mat4::orthographic_rh(-4.0, 4.0, -3.0, 3.0, 0.1, 50.0),
            true,
            DepthConvention::Standard,
            false,
            -1.0,
        ),
        (
            Mat4::orthographic_rh(-4.0, 4.0, -3.0, 3.0, 50.0, 0.1),
            true,
            DepthConvention::ReversedZ,
            false,
            -1.0,
        ),
        (
            Mat4::orthographic_lh(-4.0, 4.0, -3.0, 3.0, 0.1, 50.0),
            true,
            DepthConvention::Standard,
            false,
            1.0,
        ),
    ];
    for (i, (p, ortho, conv, inf, fwd)) in cases.into_iter().enumerate() {
        let c = Camera::from_projection(p).unwrap();
        assert_eq!(c.is_orthographic(), ortho, "case {i}");
        assert_eq!(c.convention(), conv, "case {i}");
        assert_eq!(c.has_infinite_far(), inf, "case {i}");
        assert_eq!(c.forward_sign(), fwd, "case {i}");
        assert!((c.near() - 0.1).abs() < 1e-4, "case {i}: near {}", c.near());
        for dist in [0.2f32, 1.0, 7.5, 30.0] {
            let d = depth_at(p, dist, fwd);
            let back = c.linear_depth(0.3, -0.2, d);
            assert!(
                (back - dist).abs() <= dist * 2e-4,
                "case {i}: {dist} -> {d} -> {back}"
            );
        }
        assert_eq!(c.linear_depth(0.0, 0.0, c.sky_depth()), f32::INFINITY);
    }
}

#[test]
fn jitter_shifts_ndc_and_keeps_depth() {
    let base = Mat4::perspective_infinite_reverse_rh(1.0, 1.5, 0.1);
    let jittered = Camera::jittered(base, glam::Vec2::new(0.25, -0.5), 200, 100);
    let (a, b) = (
        Camera::from_projection(base).unwrap(),
        Camera::from_projection(jittered).unwrap(),
    );
    let p = Vec3::new(0.7, -0.3, -4.0);
    let (pa, pb) = (a.project(p), b.project(p));
    assert!(
        (pb.0 - pa.0 - 2.0 * 0.25 / 200.0).abs() < 1e-6
            && (pb.1 - pa.1 + 2.0 * 0.5 / 100.0).abs() < 1e-6
    );
    for d in [0.9f32, 0.3, 0.01] {
        assert!((a.view_z(d) - b.view_z(d)).abs() < 1e-6 * a.view_z(d).abs());
    }
    // The coefficient path agrees with the full inverse on a jittered matrix.
    let v = b.view_from_ndc(0.2, -0.6, -3.0);
    let q = b.project(v);
    assert!((q.0 - 0.2).abs() < 1e-5 && (q.1 + 0.6).abs() < 1e-5);
}

#[test]
fn non_projections_are_rejected_with_a_reason() {
    let nan = Mat4::from_cols_array(&[f32::NAN; 16]);
    let msg = Camera::from_projection(nan).unwrap_err().to_string();
    assert!(msg.contains("NaN"), "{msg}");
    let msg = Camera::from_projection(Mat4::ZERO).unwrap_err().to_string();
    assert!(msg.contains("not invertible"), "{msg}");
    let mut skew = Mat4::perspective_rh(1.0, 1.0, 0.1, 10.0);
    skew.x_axis.w = 0.5;
    let msg = Camera::from_projection(skew).unwrap_err().to_string();
    assert!(msg.contains("w row"), "{msg}");
}
