//! The camera, derived from the projection matrix alone: whether it is
//! perspective or orthographic, which way depth runs (standard or reversed-Z),
//! whether the far plane is at infinity, and which view-space axis points
//! forward. Nothing assumes a convention; everything is read off the matrix.

use crate::error::{Error, Result};
use glam::{DMat3, DVec4, Mat3, Mat4, Vec3, Vec4};

/// Which way hardware depth runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DepthConvention {
    /// Near plane at 0, far plane (and cleared sky) at 1.
    Standard,
    /// Near plane at 1, far plane (and cleared sky) at 0.
    ReversedZ,
}

/// A projection and what vkao derived from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    projection: Mat4,
    view: Mat4,
    /// Whether [`Camera::with_view`] gave `view`: world-space normals need
    /// it, and an identity standing in for a missing one would shade them
    /// wrongly without a word.
    view_given: bool,
    /// `view`'s inverse from [`checked_inverse`], kept so no consumer has to
    /// invert in f32 again a view whose f32 determinant leaves the range.
    view_inverse: Mat4,
    /// From [`normal_matrix_of`], for the same reason.
    normal: Mat3,
    inverse: Mat4,
    orthographic: bool,
    convention: DepthConvention,
    infinite_far: bool,
    /// Sign of view-space z in front of the camera (-1 for right-handed views).
    forward: f32,
    near: f32,
    far: f32,
}

/// An AO shader's push block (a generated `Push`) with the members every
/// such block opens with filled from the camera (the projection rows, the
/// rows of the world-to-view normal matrix, the sky depth and the forward
/// sign) and the technique's own members as given. A struct literal, so a
/// member left out still fails to compile.
macro_rules! camera_push {
    ($push:path, $camera:expr, { $($member:ident: $value:expr),* $(,)? }) => {{
        let camera: &$crate::ao::Camera = $camera;
        let rows = camera.shader_rows();
        $push {
            camera_x: rows.camera_x,
            camera_y: rows.camera_y,
            camera_zw: rows.camera_zw,
            world_to_view_x: rows.world_to_view[0],
            world_to_view_y: rows.world_to_view[1],
            world_to_view_z: rows.world_to_view[2],
            sky_depth: camera.sky_depth(),
            forward: camera.forward_sign(),
            $($member: $value),*
        }
    }};
}
pub(crate) use camera_push;

/// A depth-linearising shader's push block (glsl/common/linearize.glsl's
/// members: the inverse projection's z and w rows, the inverse size of a
/// `w`×`h` depth image, forward sign and sky depth) with the shader's own
/// members as given.
macro_rules! linearize_push {
    ($push:path, $camera:expr, ($w:expr, $h:expr), { $($member:ident: $value:expr),* $(,)? }) => {{
        let camera: &$crate::ao::Camera = $camera;
        let [row_z, row_w] = camera.linearize_rows();
        $push {
            inv_row_z: row_z.to_array(),
            inv_row_w: row_w.to_array(),
            inv_size: [1.0 / $w as f32, 1.0 / $h as f32],
            forward: camera.forward_sign(),
            sky_depth: camera.sky_depth(),
            $($member: $value),*
        }
    }};
}
pub(crate) use linearize_push;

/// See [`Camera::shader_rows`].
pub(crate) struct ShaderRows {
    pub camera_x: [f32; 3],
    pub camera_y: [f32; 3],
    pub camera_zw: [f32; 4],
    pub world_to_view: [[f32; 3]; 3],
}

fn invalid(problem: String) -> Error {
    Error::InvalidInput {
        what: "projection matrix",
        problem,
    }
}

/// Largest [`scale_free_condition`] of a matrix accepted as invertible. f32
/// inverts with a relative error up to about the condition number times
/// 1.2e-7, so this keeps that error near 1%; real projections and views
/// measure below 10.
const MAX_CONDITION: f64 = 1e5;

/// The smallest condition number (infinity norm) that scaling the rows and
/// columns of `m` can reach: the Perron root of |m⁻¹|·|m| (Bauer, 1963).
/// Infinite when `m` is singular.
///
/// The determinant and the plain condition number depend on units: an
/// orthographic projection 20000 wide or a view scaled by 1e-4 is as
/// invertible in floating point as one at unit scale, yet its determinant is
/// tiny, and a view far from the origin has a large plain condition number
/// from its translation alone. This measure is the same for all of them
/// (a translation leaves it at its linear part's), so what is left says only
/// how close to singular `m` is.
fn scale_free_condition(m: Mat4) -> f64 {
    // f64 holds the determinant and inverse of any finite f32 matrix.
    let a = m.as_dmat4();
    let det = a.determinant();
    if det == 0.0 || !det.is_finite() {
        return f64::INFINITY;
    }
    let inverse = a.inverse();
    if !inverse.is_finite() {
        return f64::INFINITY;
    }
    let b = inverse.abs() * a.abs();
    // Power iteration from a positive vector: every step's largest ratio
    // (b·x)ᵢ / xᵢ bounds the Perron root from above (Collatz–Wielandt).
    let mut x = DVec4::ONE;
    let mut bound = f64::INFINITY;
    for _ in 0..64 {
        let y = b * x;
        bound = bound.min((y / x).max_element());
        x = (y / y.max_element()).max(DVec4::splat(f64::MIN_POSITIVE));
    }
    if bound.is_finite() {
        bound
    } else {
        f64::INFINITY
    }
}

/// `m`'s inverse, or why it has none usable in f32. The f32 inverse is kept
/// when it is sound (as it always was); f64 takes over where f32's
/// determinant underflows or overflows although the matrix is well
/// conditioned, as for a view scaled by 1e-13 or 1e13.
fn checked_inverse(m: Mat4) -> std::result::Result<Mat4, String> {
    let condition = scale_free_condition(m);
    if condition > MAX_CONDITION {
        return Err(if condition.is_finite() {
            format!("it is too close to singular to invert in f32 (condition number {condition:.1e} in the best units for its rows and columns; at most {MAX_CONDITION:.0e} is accepted)")
        } else {
            "it is singular (a zero row or column, or rows that depend on each other)".into()
        });
    }
    let det = m.determinant();
    let inverse = m.inverse();
    // Both the determinant and its reciprocal must be normal f32s: one that
    // overflows (a view scaled by 1e13) has reciprocal 0, and glam's
    // inverse is then zeros or NaN depending on how it is vectorised.
    if det.abs() >= f32::MIN_POSITIVE
        && det.abs().recip() >= f32::MIN_POSITIVE
        && inverse.is_finite()
    {
        return Ok(inverse);
    }
    let inverse = m.as_dmat4().inverse().as_mat4();
    if inverse.is_finite() {
        Ok(inverse)
    } else {
        Err("its inverse has elements beyond f32's range".into())
    }
}

/// Bound on how much the normal matrix may stretch or shrink a unit normal.
/// Every consumer normalises `N·n` in f32, summing its squared components
/// on the way; keeping its length within [1e-18, 1e18] keeps that sum
/// (1e-36 to 3e36) inside f32's normal range (1.2e-38 to 3.4e38) with room
/// to spare, so it neither overflows nor drops to a denormal that a GPU
/// flushes to zero.
const MAX_NORMAL_STRETCH: f64 = 1e18;

/// The normal matrix of `view`: the inverse transpose of its upper 3×3, up
/// to a positive factor (every consumer normalises the normals it maps), or
/// why f32 cannot hold a usable one.
///
/// f32's own inverse is kept whenever it is sound, so ordinary views get
/// exactly the matrix they always did. It is not sound where the 3×3's f32
/// determinant underflows or overflows although the matrix is well
/// conditioned, as for a view scaled by 1e-13 (determinant 1e-39, whose
/// reciprocal is infinite) or 1e13 (determinant infinite, so a zero matrix).
/// There f64, which holds the determinant and inverse of any finite f32
/// 3×3, computes it, and a power of two (exact in f64) brings its largest
/// element to [0.5, 1). One factor for the whole matrix, not one per column
/// or row: those would change the directions it maps normals to whenever the
/// view scales its axes differently.
fn normal_matrix_of(view: Mat4) -> std::result::Result<Mat3, String> {
    let a = Mat3::from_mat4(view);
    let a64 = a.as_dmat3();
    let det = a64.determinant();
    let exact = a64.inverse().transpose();
    if det == 0.0 || !det.is_finite() || !exact.is_finite() {
        return Err("its upper 3×3, which maps world-space normals, is singular (a zero row or column, or rows that depend on each other)".into());
    }
    let largest = |m: DMat3| m.abs().to_cols_array().into_iter().fold(0.0, f64::max);
    let frobenius = |m: DMat3| m.to_cols_array().iter().map(|v| v * v).sum::<f64>().sqrt();
    // With N = c·A⁻ᵀ, |N·n| for a unit n lies between 1/|N⁻¹|_F = c/|A|_F
    // and |N|_F.
    let stretch_ok = |n: DMat3, c: f64| {
        frobenius(n) <= MAX_NORMAL_STRETCH && frobenius(a64) / c <= MAX_NORMAL_STRETCH
    };
    let f32_path = a.inverse().transpose();
    // Agreement with the f64 inverse catches what finiteness alone misses: an
    // overflowed determinant gives an all-zero, finite matrix.
    let error = largest(f32_path.as_dmat3() - exact);
    if f32_path.is_finite()
        && error <= 1e-5 * largest(exact)
        && stretch_ok(f32_path.as_dmat3(), 1.0)
    {
        return Ok(f32_path);
    }
    let c = 2f64.powi(-(largest(exact).log2().floor() as i32) - 1);
    let scaled = exact * c;
    if !stretch_ok(scaled, c) {
        return Err(format!(
            "its upper 3×3 scales some directions about {:.0e} times more than others, so world-space normals mapped through it in f32 would underflow; pass a view whose axes are scaled within {MAX_NORMAL_STRETCH:.0e} of each other (e.g. Mat4::look_at_rh, times a near-uniform scale)",
            frobenius(a64) * frobenius(exact)
        ));
    }
    Ok(scaled.as_mat3())
}

impl Camera {
    /// Derives the camera from a Vulkan projection (clip = P · view, NDC y
    /// down, depth in [0, 1]). Rejects matrices that are not projections.
    ///
    /// For orthographic projections the forward axis is the one the depth
    /// range lies on; when the range straddles z = 0 the right-handed
    /// convention (looking down −z) is assumed.
    pub fn from_projection(projection: Mat4) -> Result<Self> {
        let cols = projection.to_cols_array();
        if cols.iter().any(|v| !v.is_finite()) {
            return Err(invalid("it contains NaN or infinite elements; pass a finite perspective or orthographic projection".into()));
        }
        let inverse = checked_inverse(projection).map_err(|why| invalid(format!("it is not invertible: {why}; build it with e.g. Mat4::perspective_rh or Mat4::orthographic_rh")))?;
        // Relative to each row's largest element, like the invertibility
        // test, so the matrix's scale does not decide its kind.
        let size = |row: Vec4| row.abs().max_element();
        let w_row = projection.row(3);
        if w_row.x.abs() > 1e-6 * size(w_row) || w_row.y.abs() > 1e-6 * size(w_row) {
            return Err(invalid(format!("its w row {w_row} depends on x or y, so it is not a perspective or orthographic projection")));
        }
        let (x_row, y_row, z_row) = (projection.row(0), projection.row(1), projection.row(2));
        if x_row.y.abs() > 1e-6 * size(x_row)
            || y_row.x.abs() > 1e-6 * size(y_row)
            || z_row.x.abs() > 1e-6 * size(z_row)
            || z_row.y.abs() > 1e-6 * size(z_row)
        {
            return Err(invalid(format!(
                "it mixes x and y (rows {x_row}, {y_row}, {z_row}); skewed and oblique-clipped projections are not supported, use a standard perspective or orthographic one (jitter and off-centre frusta are fine)"
            )));
        }
        // An invertible matrix has no zero w row, so an orthographic one's
        // w element is its largest.
        let orthographic = w_row.z.abs() <= 1e-9 * size(w_row);
        let view_z = |d: f32| {
            let v = inverse * Vec4::new(0.0, 0.0, d, 1.0);
            v.z / v.w
        };
        let forward = if orthographic {
            let (z0, z1) = (view_z(0.0), view_z(1.0));
            if z0 >= 0.0 && z1 >= 0.0 {
                1.0
            } else {
                -1.0
            }
        } else {
            w_row.z.signum()
        };
        // Distance in front of the eye plane at the two ends of the depth range.
        let dist = |d: f32| {
            let v = inverse * Vec4::new(0.0, 0.0, d, 1.0);
            if v.w.abs() < 1e-30 {
                f32::INFINITY
            } else {
                forward * v.z / v.w
            }
        };
        let (d0, d1) = (dist(0.0), dist(1.0));
        let convention = if d1 >= d0 {
            DepthConvention::Standard
        } else {
            DepthConvention::ReversedZ
        };
        let (near, far) = if convention == DepthConvention::Standard {
            (d0, d1)
        } else {
            (d1, d0)
        };
        if !near.is_finite() || (!orthographic && near <= 0.0) {
            return Err(invalid(format!(
                "its near plane is at distance {near}, which is not in front of the eye"
            )));
        }
        let infinite_far = !far.is_finite() || far > 1e30;
        Ok(Self {
            projection,
            view: Mat4::IDENTITY,
            view_given: false,
            view_inverse: Mat4::IDENTITY,
            // The identity's f32 inverse transpose is exactly the identity.
            normal: Mat3::IDENTITY,
            inverse,
            orthographic,
            convention,
            infinite_far,
            forward,
            near,
            far: if infinite_far { f32::INFINITY } else { far },
        })
    }

    /// The projection matrix.
    pub fn projection(&self) -> Mat4 {
        self.projection
    }
    /// Its inverse.
    pub fn inverse_projection(&self) -> Mat4 {
        self.inverse
    }
    /// Whether the projection is orthographic.
    pub fn is_orthographic(&self) -> bool {
        self.orthographic
    }
    /// Standard or reversed-Z.
    pub fn convention(&self) -> DepthConvention {
        self.convention
    }
    /// Whether the far plane is at infinity.
    pub fn has_infinite_far(&self) -> bool {
        self.infinite_far
    }
    /// Sign of view-space z in front of the camera.
    pub fn forward_sign(&self) -> f32 {
        self.forward
    }
    /// Distance of the near plane.
    pub fn near(&self) -> f32 {
        self.near
    }
    /// Distance of the far plane (infinite for infinite projections).
    pub fn far(&self) -> f32 {
        self.far
    }
    /// The depth a cleared (sky) pixel holds.
    pub fn sky_depth(&self) -> f32 {
        match self.convention {
            DepthConvention::Standard => 1.0,
            DepthConvention::ReversedZ => 0.0,
        }
    }
    /// Whether hardware depth `d` is sky: the cleared value, or anything a
    /// depth test cannot leave (NaN, infinities, values outside [0, 1]).
    pub fn is_sky(&self, d: f32) -> bool {
        !(0.0..=1.0).contains(&d)
            || match self.convention {
                DepthConvention::Standard => d >= 1.0,
                DepthConvention::ReversedZ => d <= 0.0,
            }
    }

    /// NDC coordinates of the centre of pixel (x, y) in a `width`×`height` image.
    pub fn pixel_ndc(x: u32, y: u32, width: u32, height: u32) -> (f32, f32) {
        (
            (x as f32 + 0.5) / width as f32 * 2.0 - 1.0,
            (y as f32 + 0.5) / height as f32 * 2.0 - 1.0,
        )
    }

    /// Distance along the view axis of the point at NDC (x, y, d); +∞ for sky.
    pub fn linear_depth(&self, ndc_x: f32, ndc_y: f32, d: f32) -> f32 {
        if self.is_sky(d) {
            return f32::INFINITY;
        }
        let [rz, rw] = self.linearize_rows();
        let v = Vec4::new(ndc_x, ndc_y, d, 1.0);
        self.forward * rz.dot(v) / rw.dot(v)
    }

    /// View-space position of the point at NDC (x, y, d).
    pub fn view_position(&self, ndc_x: f32, ndc_y: f32, d: f32) -> Vec3 {
        let v = self.inverse * Vec4::new(ndc_x, ndc_y, d, 1.0);
        v.truncate() / v.w
    }

    /// The same camera with a view matrix, needed to bring world-space
    /// normals into view space.
    pub fn with_view(mut self, view: Mat4) -> Result<Self> {
        let bad = |problem: String| Error::InvalidInput {
            what: "view matrix",
            problem,
        };
        if !view.is_finite() {
            return Err(bad(
                "it contains NaN or infinite elements; pass the finite world-to-view transform"
                    .into(),
            ));
        }
        // Both inverses are kept: checking them and inverting again in f32
        // later is how a view scaled by 1e-13 passed here yet gave an
        // infinite normal matrix.
        let view_inverse = checked_inverse(view).map_err(|why| {
            bad(format!(
                "it is not invertible: {why}; pass the world-to-view transform, e.g. Mat4::look_at_rh"
            ))
        })?;
        self.normal = normal_matrix_of(view).map_err(bad)?;
        self.view = view;
        self.view_given = true;
        self.view_inverse = view_inverse;
        Ok(self)
    }
    /// Whether a view matrix was given ([`Camera::with_view`]).
    pub fn has_view(&self) -> bool {
        self.view_given
    }
    /// The view matrix (identity unless set).
    pub fn view(&self) -> Mat4 {
        self.view
    }
    /// The view matrix's inverse (view to world), finite and correct for
    /// every view [`Camera::with_view`] accepts; `view().inverse()` in f32 is
    /// infinite or zero for views scaled by 1e-13 or 1e13.
    pub fn view_inverse(&self) -> Mat4 {
        self.view_inverse
    }
    /// Rotation of world-space normals into view space: the inverse
    /// transpose of the view's upper 3×3, so non-uniform scale is handled
    /// too. Normalise what it maps: for views whose scale puts that 3×3's
    /// determinant outside f32's range (about 1e-13 or 1e13 and beyond) it is
    /// returned times a power of two, which keeps its elements near 1.
    pub fn normal_matrix(&self) -> Mat3 {
        self.normal
    }

    /// `projection` moved by `jitter` pixels (TAA sub-pixel jitter) for a
    /// `width`×`height` target: every point's NDC shifts by 2·jitter/size.
    pub fn jittered(projection: Mat4, jitter: glam::Vec2, width: u32, height: u32) -> Mat4 {
        let (ox, oy) = (
            2.0 * jitter.x / width.max(1) as f32,
            2.0 * jitter.y / height.max(1) as f32,
        );
        let mut rows = [
            projection.row(0),
            projection.row(1),
            projection.row(2),
            projection.row(3),
        ];
        rows[0] += ox * rows[3];
        rows[1] += oy * rows[3];
        Mat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose()
    }

    /// What every AO shader's push block opens with, by its members' names:
    /// the projection rows (`camera_x`, `camera_y`, `camera_zw`) and the
    /// rows of the world-to-view normal matrix (`world_to_view_*`).
    pub(crate) fn shader_rows(&self) -> ShaderRows {
        let [px, py, pzw] = self.shader_coefficients();
        let m = self.normal.transpose();
        ShaderRows {
            camera_x: [px[0], px[1], px[2]],
            camera_y: [py[0], py[1], py[2]],
            camera_zw: pzw,
            world_to_view: [
                m.x_axis.to_array(),
                m.y_axis.to_array(),
                m.z_axis.to_array(),
            ],
        }
    }

    /// The projection coefficients shaders use (glsl/common/camera.glsl):
    /// x row (P00, P02, P03), y row (P11, P12, P13), and (P22, P23, P32, P33).
    pub fn shader_coefficients(&self) -> [[f32; 4]; 3] {
        let p = |r: usize, c: usize| self.projection.col(c)[r];
        [
            [p(0, 0), p(0, 2), p(0, 3), 0.0],
            [p(1, 1), p(1, 2), p(1, 3), 0.0],
            [p(2, 2), p(2, 3), p(3, 2), p(3, 3)],
        ]
    }

    /// View-space z of hardware depth `d` (the shader's `vkao_view_z`).
    pub fn view_z(&self, d: f32) -> f32 {
        let [_, _, zw] = self.shader_coefficients();
        (zw[3] * d - zw[1]) / (zw[0] - zw[2] * d)
    }

    /// View-space position on the ray through `ndc` at view-space `z`.
    pub fn view_from_ndc(&self, ndc_x: f32, ndc_y: f32, z: f32) -> Vec3 {
        let [px, py, zw] = self.shader_coefficients();
        let w = zw[2] * z + zw[3];
        Vec3::new(
            (ndc_x * w - px[1] * z - px[2]) / px[0],
            (ndc_y * w - py[1] * z - py[2]) / py[0],
            z,
        )
    }

    /// NDC x, y of a view-space point (the shader's `vkao_project`).
    pub fn project(&self, v: Vec3) -> (f32, f32) {
        let [px, py, zw] = self.shader_coefficients();
        let w = zw[2] * v.z + zw[3];
        (
            (px[0] * v.x + px[1] * v.z + px[2]) / w,
            (py[0] * v.y + py[1] * v.z + py[2]) / w,
        )
    }

    /// Unit vector from a view-space point towards the eye.
    pub fn to_eye(&self, v: Vec3) -> Vec3 {
        if self.orthographic {
            Vec3::new(0.0, 0.0, -self.forward)
        } else {
            -v.normalize_or_zero()
        }
    }

    /// Rows 2 and 3 of the inverse projection: linear depth is
    /// forward · (row_z · ndc) / (row_w · ndc). Shaders get these.
    pub fn linearize_rows(&self) -> [Vec4; 2] {
        [self.inverse.row(2), self.inverse.row(3)]
    }
}

#[cfg(test)]
mod tests;
