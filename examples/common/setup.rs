//! Set-up shared by the examples: the engine-like camera for a scene and a
//! G-buffer rendered once into images the examples own.

use ash::vk;
use glam::{DMat4, DVec3, Mat4, Vec3};
use vkao::ao::{Camera, NormalSpace};
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::scene::gbuffer::GBufferPass;
use vkao::scene::Scene;

/// The camera an engine would use for `scene`: a reversed-Z perspective, y
/// down, from the scene's default view unless overridden. Returns (camera,
/// eye, target, vertical fov in degrees).
///
/// The default view keeps the scene's own near and far planes, so its
/// images stay as they were. An `eye` or `target` of the caller's keeps them
/// too while they hold all of the scene seen from there, and otherwise takes
/// [`Scene::clip_planes`]: the default planes of a large scene framed from
/// afar would cut away everything near an eye placed inside it.
pub fn engine_camera(
    scene: &Scene,
    eye: Option<Vec3>,
    target: Option<Vec3>,
    fov_y: Option<f32>,
    width: u32,
    height: u32,
) -> vkao::Result<(Camera, Vec3, Vec3, f32)> {
    let given = (eye.is_some(), target.is_some());
    let eye = eye.unwrap_or(scene.camera.eye);
    let target = target.unwrap_or(scene.camera.target);
    let fov = fov_y.unwrap_or(scene.camera.fov_y_degrees);
    // Exact equality: any other pair has a direction, found in f64 below
    // even where f32 cannot (points closer than about 1e-19).
    if eye == target {
        // Only flags the user gave are blamed; the rest is the scene's.
        let problem = match given {
            (true, true) => "--eye and --target are the same point; move one of them".to_owned(),
            (true, false) => format!(
                "--eye {eye} is the scene's default target; give a --target as well"
            ),
            (false, true) => format!(
                "--target {target} is where the scene's default camera stands; give an --eye as well"
            ),
            (false, false) => format!(
                "the scene's default camera stands on its own target {target}; give --eye and --target"
            ),
        };
        return Err(vkao::Error::InvalidInput {
            what: "camera",
            problem,
        });
    }
    let direction = (target.as_dvec3() - eye.as_dvec3()).normalize();
    let (up, dup) = if direction.cross(DVec3::Y).length() < 1e-3 {
        (Vec3::Z, DVec3::Z)
    } else {
        (Vec3::Y, DVec3::Y)
    };
    let mut view = Mat4::look_at_rh(eye, target, up);
    if !view.is_finite() {
        view = DMat4::look_at_rh(eye.as_dvec3(), target.as_dvec3(), dup).as_mat4();
    }
    let aspect = width as f32 / height as f32;
    let (near, far) = (scene.camera.near, scene.camera.far);
    let (near, far) = match (given, scene.clip_planes(eye, fov, aspect)) {
        ((false, false), _) | (_, None) => (near, far),
        (_, Some((n, f))) if near <= n && far >= f => (near, far),
        (_, Some(planes)) => planes,
    };
    let mut proj = Mat4::perspective_rh(fov.to_radians(), aspect, far, near);
    proj.y_axis.y = -proj.y_axis.y;
    // A camera the flags placed where f32 cannot hold its planes (--eye
    // 1e38,1e38,1e38, say) is the flags' fault: name them.
    let blame = |e: vkao::Error| {
        match given {
        (false, false) => e,
        _ => vkao::Error::InvalidInput {
            what: "camera",
            problem: format!(
                "--eye {eye} / --target {target} give no usable camera ({e}); place them nearer the scene"
            ),
        },
    }
    };
    let camera = Camera::from_projection(proj)
        .and_then(|c| c.with_view(view))
        .map_err(blame)?;
    Ok((camera, eye, target, fov))
}

/// Depth (D32) and view-space normals (RGBA16F) of a scene, left in
/// ComputeSampledRead for AO passes.
pub struct GBuffer {
    /// Hardware depth.
    pub depth: Image,
    /// View-space normals.
    pub normals: Image,
}

impl GBuffer {
    /// Rasterises `scene` once.
    pub fn render(
        gpu: &vkao::Gpu,
        scene: &Scene,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> vkao::Result<Self> {
        let pass = GBufferPass::new(gpu)?;
        let buffers = pass.upload(&scene.mesh)?;
        let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC;
        let depth = Image::new(
            gpu,
            "scene depth",
            ImageDesc::new_2d(width, height, vk::Format::D32_SFLOAT),
            usage | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        )?;
        let normals = Image::new(
            gpu,
            "scene normals",
            ImageDesc::new_2d(width, height, vk::Format::R16G16B16A16_SFLOAT),
            usage | vk::ImageUsageFlags::COLOR_ATTACHMENT,
        )?;
        let mut ex = GraphExecutor::new(gpu, LaneMode::Single)?;
        let mut g = FrameGraph::new();
        let d = g.import_image("scene depth", depth.import(Access::Nothing));
        let n = g.import_image("scene normals", normals.import(Access::Nothing));
        let (d, n) = pass.add(&mut g, &buffers, camera, d, n, NormalSpace::View)?;
        g.export_image(
            d,
            ExportState {
                access: Access::ComputeSampledRead,
                queue_family: None,
            },
        );
        g.export_image(
            n,
            ExportState {
                access: Access::ComputeSampledRead,
                queue_family: None,
            },
        );
        ex.execute(g)?;
        ex.wait_idle()?;
        Ok(Self { depth, normals })
    }

    /// Hardware depth values, read back.
    pub fn depth_values(&self) -> vkao::Result<Vec<f32>> {
        Ok(self
            .depth
            .download(Access::ComputeSampledRead)?
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
}
