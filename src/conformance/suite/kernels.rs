//! Cases for the shared passes: linearize, the kernels, the engine's
//! lighting pass and the G-buffer.

use super::*;

pub(super) fn linearize(gpu: &Gpu) -> Vec<Comparison> {
    let inp = input(gpu, 1);
    let lin = Linearize::new(gpu).unwrap();
    let want = crate::reference::linearize_depth(&inp.camera, &inp.hw, W, H);
    [vk::Format::R32_SFLOAT, vk::Format::R16_SFLOAT]
        .into_iter()
        .map(|f| {
            let mut g = FrameGraph::new();
            let d = g.import_image("depth", inp.depth.import(Access::ComputeSampledRead));
            let l = lin
                .add(&mut g, &inp.camera, d, f, QueueClass::Graphics)
                .unwrap();
            let img = grab(gpu, &mut g, l);
            execute(gpu, g);
            let got = channel(&img.download(Access::TransferSrc).unwrap(), f, 0);
            // R16F keeps 11 significant bits, rounded either way.
            let (tol_mean, tol_max) = if f == vk::Format::R16_SFLOAT {
                (F16_ULP / 2.0, F16_ULP)
            } else {
                (1e-6, 1e-5)
            };
            Comparison::new(
                format!("linear depth, {f:?}, relative"),
                &got,
                &want,
                rel_err,
                tol_mean,
                Bound::Max(tol_max),
            )
        })
        .collect()
}

/// One dispatch of `module` over W×H: `sources` sampled at bindings 0..n,
/// the R32F or R8 result stored at binding n.
pub(super) fn one_pass(
    gpu: &Gpu,
    module: &str,
    spec: &SpecConstants,
    sources: &[&Image],
    out_format: vk::Format,
    push: Vec<u8>,
) -> Vec<f32> {
    let pipe = ComputePipeline::new(gpu, module, spec).unwrap();
    let out = output_image(gpu, W, H, out_format);
    let mut g = FrameGraph::new();
    let srcs: Vec<ImageHandle> = sources
        .iter()
        .map(|s| g.import_image("source", s.import(Access::ComputeSampledRead)))
        .collect();
    let o = g.import_image("result", out.import(Access::Nothing));
    let mut p = g.add_pass(module, QueueClass::Graphics);
    for s in &srcs {
        p.read(*s, Access::ComputeSampledRead);
    }
    let o = p.write(o, Access::ComputeStorageWrite);
    p.record(move |ctx| {
        let mut b: Vec<Binding> = srcs
            .iter()
            .enumerate()
            .map(|(i, s)| Binding::sampled(i as u32, *s))
            .collect();
        b.push(Binding::storage(srcs.len() as u32, o));
        ctx.dispatch(&pipe, &b, &push, pipe.groups_for(W, H, 1))
    });
    export_for_readback(&mut g, o);
    execute(gpu, g);
    channel(&out.download(Access::TransferSrc).unwrap(), out_format, 0)
}

pub(super) fn floats(v: &[f32]) -> Vec<u8> {
    f32_bytes(v)
}

pub(super) fn kernels(gpu: &Gpu) -> Vec<Comparison> {
    let a = random_f32(11, (W * H) as usize, -4.0, 4.0);
    let b = random_f32(12, (W * H) as usize, -4.0, 4.0);
    let ia = r32f_input(gpu, "a", W, H, &a);
    let ib = r32f_input(gpu, "b", W, H, &b);
    let affine = one_pass(
        gpu,
        "test_affine",
        &SpecConstants::new(),
        &[&ia],
        vk::Format::R32_SFLOAT,
        floats(&[2.5, -1.0]),
    );
    let want_affine: Vec<f32> = a.iter().map(|v| 2.5 * v - 1.0).collect();
    let mut rows = vec![Comparison::abs(
        "2.5·a − 1",
        &affine,
        &want_affine,
        1e-6,
        Bound::Max(1e-5),
    )];
    let combine = one_pass(
        gpu,
        "test_combine",
        &SpecConstants::new().f32(0, 0.75),
        &[&ia, &ib],
        vk::Format::R32_SFLOAT,
        floats(&[0.5, -2.0]),
    );
    let want_combine: Vec<f32> = a
        .iter()
        .zip(&b)
        .map(|(x, y)| 0.5 * x - 2.0 * y + 0.75)
        .collect();
    rows.push(Comparison::abs(
        "0.5·a − 2·b + EXTRA (spec constant 0.75)",
        &combine,
        &want_combine,
        1e-6,
        Bound::Max(1e-5),
    ));
    let depth = random_f32(13, (W * H) as usize, 0.0, 3.0);
    let idepth = r32f_input(gpu, "depth", W, H, &depth);
    let floor = one_pass(
        gpu,
        "floor",
        &SpecConstants::new(),
        &[&idepth],
        vk::Format::R8_UNORM,
        Vec::new(),
    );
    let want_floor: Vec<f32> = depth.iter().map(|d| unorm8(d.fract())).collect();
    rows.push(Comparison::abs(
        "fract(depth) as R8",
        &floor,
        &want_floor,
        0.01 * UNIT,
        Bound::Max(UNIT),
    ));
    rows
}

pub(super) fn engine_lighting(gpu: &Gpu) -> Vec<Comparison> {
    let inp = input(gpu, 5);
    let normals = Normals::new(gpu, &inp);
    let ao_values: Vec<u8> = random_f32(6, (W * H) as usize, 0.0, 1.0)
        .iter()
        .map(|v| (v * 255.0).round() as u8)
        .collect();
    let ao = Image::new(
        gpu,
        "ao",
        ImageDesc::new_2d(W, H, vk::Format::R8_UNORM),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )
    .unwrap();
    ao.upload(&ao_values, Access::Nothing, Access::ComputeSampledRead)
        .unwrap();
    let (to_light, albedo, ambient, sky) = (
        Vec3::new(0.3, 0.8, 0.5),
        Vec3::new(0.9, 0.7, 0.5),
        0.6,
        Vec3::new(0.2, 0.3, 0.4),
    );
    // The left third shows the AO alone.
    let split = (W / 3) as f32;
    let push = crate::shader::interface::engine_lighting::Push {
        to_light: to_light.to_array(),
        split_column: split,
        albedo: albedo.to_array(),
        ambient,
        sky: sky.to_array(),
    }
    .as_bytes()
    .to_vec();
    let got = one_pass(
        gpu,
        "engine_lighting",
        &SpecConstants::new(),
        &[&normals.image, &ao],
        vk::Format::R8G8B8A8_UNORM,
        push,
    );
    let want: Vec<f32> = normals
        .texels
        .iter()
        .zip(&ao_values)
        .enumerate()
        .map(|(i, (t, &a))| {
            let n = Vec3::new(t[0], t[1], t[2]);
            if n.length_squared() < 1e-6 {
                return unorm8(sky.x);
            }
            let a = a as f32 / 255.0;
            if ((i as u32 % W) as f32) < split {
                return unorm8(a);
            }
            let direct = n.normalize().dot(to_light.normalize()).max(0.0);
            unorm8(albedo.x * (ambient * a + (1.0 - ambient) * direct))
        })
        .collect();
    vec![Comparison::abs(
        "lit red channel, AO alone left of the split",
        &got,
        &want,
        0.1 * UNIT,
        Bound::Max(UNIT),
    )]
}

pub(super) fn gbuffer(gpu: &Gpu) -> Vec<Comparison> {
    use crate::reference::raytrace::Bvh;
    use crate::scene::gbuffer::GBufferPass;
    let (w, h) = (W, H);
    let pass = GBufferPass::new(gpu).unwrap();
    let scene = crate::scene::builtin("room").unwrap();
    let buffers = pass.upload(&scene.mesh).unwrap();
    let mut proj = glam::Mat4::perspective_rh(1.0, w as f32 / h as f32, 0.1, 100.0);
    proj.y_axis.y = -proj.y_axis.y;
    let camera = scene.camera.with_projection(proj).unwrap();
    let depth = Image::new(
        gpu,
        "depth",
        ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let normals = Image::new(
        gpu,
        "normals",
        ImageDesc::new_2d(w, h, vk::Format::R16G16B16A16_SFLOAT),
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let mut g = FrameGraph::new();
    let d = g.import_image("depth", depth.import(Access::Nothing));
    let n = g.import_image("normals", normals.import(Access::Nothing));
    let (d, n) = pass
        .add(&mut g, &buffers, &camera, d, n, NormalSpace::World)
        .unwrap();
    export_for_readback(&mut g, d);
    export_for_readback(&mut g, n);
    execute(gpu, g);
    let hw = bytes_f32(&depth.download(Access::TransferSrc).unwrap());
    let bytes = normals.download(Access::TransferSrc).unwrap();
    let texels: Vec<[f32; 4]> = bytes
        .chunks_exact(8)
        .map(|c| [0, 2, 4, 6].map(|o| f16_to_f32(u16::from_le_bytes([c[o], c[o + 1]]))))
        .collect();

    // The reference: primary rays through each pixel centre.
    let bvh = Bvh::new(&scene.mesh);
    let inv_view = camera.view().inverse();
    let eye = inv_view.transform_point3(Vec3::ZERO);
    let (mut got_z, mut want_z, mut normal_err) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..h {
        for x in 0..w {
            let (nx, ny) = Camera::pixel_ndc(x, y, w, h);
            let dir_view = camera.view_from_ndc(nx, ny, camera.forward_sign());
            let dir = inv_view.transform_vector3(dir_view).normalize();
            let i = (y * w + x) as usize;
            let z = camera.linear_depth(nx, ny, hw[i]);
            match bvh.hit(eye, dir, 1e-4, f32::INFINITY) {
                Some((t, normal)) => {
                    got_z.push(z);
                    // dir_view has unit view-axis length, so the hit's view depth is t / |dir_view|.
                    want_z.push(t / dir_view.length());
                    // The pass turns normals towards the camera; so does this.
                    let toward_eye = if normal.dot(dir) > 0.0 {
                        -normal
                    } else {
                        normal
                    };
                    let n = decode_normal(NormalEncoding::Raw, texels[i]);
                    normal_err.push(1.0 - n.dot(toward_eye));
                }
                None => {
                    got_z.push(if camera.is_sky(hw[i]) { 0.0 } else { 1.0 });
                    want_z.push(0.0);
                    normal_err.push(0.0);
                }
            }
        }
    }
    let zeros = vec![0.0; normal_err.len()];
    vec![
        Comparison::new(
            "view depth vs primary rays, relative",
            &got_z,
            &want_z,
            rel_err,
            0.01,
            Bound::MeanOnly,
        ),
        Comparison::new(
            "world normal vs the primary-ray hit normal facing the eye, 1 − cos",
            &normal_err,
            &zeros,
            abs_err,
            0.01,
            Bound::MeanOnly,
        ),
    ]
}
