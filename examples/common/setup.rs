//! Set-up shared by the examples: the engine-like camera for a scene and a
//! G-buffer rendered once into images the examples own.

use ash::vk;
use glam::{Mat4, Vec3};
use vkao::ao::{Camera, NormalSpace};
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::scene::gbuffer::GBufferPass;
use vkao::scene::Scene;

/// The camera an engine would use for `scene`: its default view unless
/// overridden, a reversed-Z perspective with the scene's near and far
/// planes, y down. Returns (camera, eye, target, vertical fov in degrees).
pub fn engine_camera(
    scene: &Scene,
    eye: Option<Vec3>,
    target: Option<Vec3>,
    fov_y: Option<f32>,
    width: u32,
    height: u32,
) -> vkao::Result<(Camera, Vec3, Vec3, f32)> {
    let eye = eye.unwrap_or(scene.camera.eye);
    let target = target.unwrap_or(scene.camera.target);
    let fov = fov_y.unwrap_or(scene.camera.fov_y_degrees);
    if (eye - target).length() < 1e-6 {
        return Err(vkao::Error::InvalidInput {
            what: "camera",
            problem: "--eye and --target are the same point".into(),
        });
    }
    let up = if (target - eye).normalize().cross(Vec3::Y).length() < 1e-3 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    let view = Mat4::look_at_rh(eye, target, up);
    let mut proj = Mat4::perspective_rh(
        fov.to_radians(),
        width as f32 / height as f32,
        scene.camera.far,
        scene.camera.near,
    );
    proj.y_axis.y = -proj.y_axis.y;
    Ok((
        Camera::from_projection(proj)?.with_view(view)?,
        eye,
        target,
        fov,
    ))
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
