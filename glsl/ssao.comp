#version 460
// Scalable ambient obscurance as Unity URP's SSAO computes it: samples in the
// normal hemisphere, the estimator max(v·n − β·z, 0) / (|v|² + ε), then
// intensity, distance falloff and contrast. Writes the packed AO texel
// (occlusion + normal) the blur passes read. Rust twin: reference::ssao.
#extension GL_EXT_control_flow_attributes : require
#include "common/vkao.glsl"
#include "common/camera.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int SAMPLE_COUNT = 8;
// Reconstruction quality (0 low, 1 medium, 2 high) or, with input
// normals, their encoding (see common/normals.glsl).
layout(constant_id = 1) const int NORMAL_MODE = 1;
layout(constant_id = 2) const bool BLUE_NOISE = true;
layout(constant_id = 3) const bool WORLD_NORMALS = false;
layout(constant_id = 4) const bool ORTHOGRAPHIC = false;

layout(set = 0, binding = 0) uniform sampler2D depth_tex;
layout(set = 0, binding = 1) uniform sampler2D noise_tex;
#ifdef NORMALS_FROM_INPUT
layout(set = 0, binding = 2) uniform sampler2D normal_tex;
#endif
layout(set = 0, binding = 3, rgba8) uniform writeonly image2D ao_out;

layout(push_constant) uniform Params {
    // The projection's own coefficients (vkao::ao::Camera::shader_coefficients):
    // camera_x = P00, P02, P03; camera_y = P11, P12, P13; camera_zw = P22, P23, P32, P33.
    vec3 camera_x;
    float inv_width;
    vec3 camera_y;
    float inv_height;
    vec4 camera_zw;
    // Rows of the world-to-view normal matrix (read for world-space normals).
    vec3 world_to_view_x;
    float radius;
    vec3 world_to_view_y;
    float intensity;
    vec3 world_to_view_z;
    float falloff_distance;
    ivec2 noise_offset;   // this frame's blue-noise texel offset
    float contrast;       // the final power
    float sky_depth;      // depth of an empty pixel: 1, or 0 for reversed-Z
    float forward;        // sign of view-space z in front of the camera
} pc;

VkaoCamera vkao_cam = VkaoCamera(pc.camera_x, pc.camera_y, pc.camera_zw);
vec2 vkao_inv_size = vec2(pc.inv_width, pc.inv_height);
ivec2 vkao_size = textureSize(depth_tex, 0);
float vkao_sky_depth = pc.sky_depth;
float vkao_forward = pc.forward;
bool vkao_ortho = ORTHOGRAPHIC;

float vkao_depth_at(ivec2 q) {
    return texelFetch(depth_tex, q, 0).r;
}

#include "common/normals.glsl"

// Estimator constants of URP's SSAO.
const float BETA = 0.002;
const float EPSILON = 0.0001;
// R2 sequence steps (plastic constant), decorrelating successive samples.
const vec2 R2_STEP = vec2(0.7548776662, 0.5698402910);
const float TAU = 6.28318530718;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, vkao_size))) {
        return;
    }
    float radius = pc.radius;
    float falloff = pc.falloff_distance;
    vec4 c = vkao_position_at(p);
    float depth_o = vkao_forward * c.z;
    if (c.w == 0.0 || depth_o > falloff) {
        imageStore(ao_out, p, vkao_pack_ao(0.0, vec3(0.0)));
        return;
    }
#ifdef NORMALS_FROM_INPUT
    vec3 n = vkao_decode_normal(NORMAL_MODE, vkao_engine_normal_texel(p));
    if (WORLD_NORMALS) {
        n = normalize(vec3(dot(pc.world_to_view_x, n), dot(pc.world_to_view_y, n), dot(pc.world_to_view_z, n)));
    }
#else
    vec3 n = vkao_reconstruct_normal(NORMAL_MODE, p, c);
#endif

    vec2 noise;
    if (BLUE_NOISE) {
        ivec2 nsize = textureSize(noise_tex, 0);
        noise = texelFetch(noise_tex, (p + pc.noise_offset) % nsize, 0).rg;
    } else {
        noise = vec2(vkao_ign(vec2(p)), vkao_ign(vec2(p) + vec2(5.588238)));
    }

    float ao = 0.0;
    // Sample s's azimuth is TAU·fract(noise.y + (s + 1)·R2_STEP.y): the
    // noise azimuth turned by the constant (s + 1)·TAU·R2_STEP.y (the fract
    // drops whole turns), so one cos/sin pair per pixel serves every sample.
    float theta0 = noise.y * TAU;
    vec2 azimuth0 = vec2(cos(theta0), sin(theta0));
    [[unroll]] for (int s = 0; s < SAMPLE_COUNT; ++s) {
        vec2 r = fract(noise + float(s + 1) * R2_STEP);
        float u = r.x * 2.0 - 1.0;
        float turn = float(s + 1) * TAU * R2_STEP.y;
        vec2 rot = vec2(cos(turn), sin(turn));
        vec2 azimuth = vkao_rotate(azimuth0, rot);
        float ring = sqrt(max(1.0 - u * u, 0.0));
        vec3 v = vec3(ring * azimuth, u);
        v = dot(v, n) < 0.0 ? -v : v;
        v *= sqrt(float(s + 1) / float(SAMPLE_COUNT)) * radius;

        vec2 ndc_s = vkao_project(vkao_cam, c.xyz + v);
        ivec2 q = ivec2(floor((ndc_s * 0.5 + 0.5) * vec2(vkao_size)));
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, vkao_size))) {
            continue;
        }
        vec4 s_pos = vkao_position_at(q);
        if (s_pos.w == 0.0) {
            continue;
        }
        float inside = abs(depth_o - vkao_forward * s_pos.z) < radius ? 1.0 : 0.0;
        vec3 d = s_pos.xyz - c.xyz;
        ao += max(dot(d, n) - BETA * depth_o, 0.0) / (dot(d, d) + EPSILON) * inside;
    }
    ao *= radius;
    float fade = 1.0 - depth_o / falloff;
    ao = pow(clamp(ao * pc.intensity * fade * fade / float(SAMPLE_COUNT), 0.0, 1.0), pc.contrast);
    imageStore(ao_out, p, vkao_pack_ao(ao, n));
}
