#version 460
// Horizon-based AO (Bavoil & Sainz 2008): per direction (randomly rotated
// per pixel), march in screen space up to the projected radius from a
// jittered start; the horizon elevation rises from the tangent angle plus an
// angle bias, and each rise adds W(r)·(sin h_i − sin h_{i−1}) with
// W(r) = 1 − r²/R², so an occluder fades in as it nears rather than popping.
// Elevations are measured from the view plane, towards the viewer.
// Writes occlusion and the pixel's view distance (RG16F), so that the blur
// reads each tap's distance instead of a depth texel and a division; the
// layered variant writes occlusion only (R8 layers), as its blur reads the
// distances from the de-interleaved layers it marched. Rust twin:
// reference::hbao.
#extension GL_EXT_control_flow_attributes : require
#include "common/vkao.glsl"
#include "common/camera.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int DIRECTIONS = 8;
layout(constant_id = 1) const int STEPS = 6;
layout(constant_id = 2) const int NORMAL_MODE = 2;
layout(constant_id = 3) const bool WORLD_NORMALS = false;
layout(constant_id = 4) const bool ORTHOGRAPHIC = false;

layout(set = 0, binding = 0) uniform sampler2D depth_tex;
#ifdef NORMALS_FROM_INPUT
layout(set = 0, binding = 2) uniform sampler2D normal_tex;
#endif
#ifdef LAYERED
// Cache-aware variant: march inside one de-interleaved layer (CACAO's
// prepare node), where neighbouring texels are two pixels apart.
layout(set = 0, binding = 1) uniform sampler2DArray layers;
layout(set = 0, binding = 3, r8) uniform writeonly image2DArray ao_out;
#else
layout(set = 0, binding = 3, rg16f) uniform writeonly image2D ao_out;
#endif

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
    float angle_bias;     // radians
    vec3 world_to_view_z;
    float strength;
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
#include "common/cacao.glsl"

const float TAU = 6.28318530718;

// Sine of the elevation of v above the view plane, towards the viewer.
float sin_elevation(vec3 v) {
    return -vkao_forward * v.z / length(v);
}

#ifdef LAYERED
int layer = int(gl_GlobalInvocationID.z);
ivec2 lq = ivec2(gl_GlobalInvocationID.xy);
#define STORE(v) imageStore(ao_out, ivec3(lq, layer), v)

// Position of layer texel t (clamped), w = 0 for sky.
vec4 sample_position(ivec2 t) {
    ivec2 lsize = textureSize(layers, 0).xy;
    t = clamp(t, ivec2(0), lsize - 1);
    float z = texelFetch(layers, ivec3(t, layer), 0).r;
    if (isinf(z)) {
        return vec4(0.0);
    }
    vec2 full = vec2(cacao_full_pixel(t, layer, vkao_size)) + 0.5;
    return vec4(vkao_view_from_ndc(vkao_cam, full * vkao_inv_size * 2.0 - 1.0, vkao_forward * z), 1.0);
}
#else
// The pixel's view distance beside its occlusion (infinite for sky).
float centre_distance = VKAO_SKY;
#define STORE(v) imageStore(ao_out, p, vec4((v).x, centre_distance, 0.0, 0.0))
#endif

void main() {
#ifdef LAYERED
    if (any(greaterThanEqual(lq, textureSize(layers, 0).xy))) {
        return;
    }
    ivec2 p = cacao_full_pixel(lq, layer, vkao_size);
    // The sample grid of a layer: texel steps are two full-resolution pixels.
    const float GRID = 2.0;
#else
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, vkao_size))) {
        return;
    }
    const float GRID = 1.0;
#endif
    vec4 c = vkao_position_at(p);
    if (c.w == 0.0) {
        STORE(vec4(0.0));
        return;
    }
#ifndef LAYERED
    centre_distance = vkao_forward * c.z;
#endif
#ifdef NORMALS_FROM_INPUT
    vec3 n = vkao_decode_normal(NORMAL_MODE, vkao_engine_normal_texel(p));
    if (WORLD_NORMALS) {
        n = normalize(vec3(dot(pc.world_to_view_x, n), dot(pc.world_to_view_y, n), dot(pc.world_to_view_z, n)));
    }
#else
    vec3 n = vkao_reconstruct_normal(NORMAL_MODE, p, c);
#endif
    float radius = pc.radius;
    float w = pc.camera_zw.z * c.z + pc.camera_zw.w;
    float r_px = radius * abs(pc.camera_x.x) / abs(w) * 0.5 / vkao_inv_size.x;
    // At least a grid cell per step; steps past the radius find nothing (r ≥ R).
    float step_px = max(r_px / float(STEPS + 1), GRID);
    if (r_px < GRID) {
        STORE(vec4(0.0));
        return;
    }
    vec2 noise = vec2(vkao_ign(vec2(p)), vkao_ign(vec2(p) + vec2(5.588238)));
    // Direction d is the noise direction turned by d·TAU/DIRECTIONS, a
    // constant rotation, so one cos/sin pair serves every direction.
    float noise_angle = noise.x * TAU / float(DIRECTIONS);
    vec2 dir0 = vec2(cos(noise_angle), sin(noise_angle));
    // sin(min(asin(x) + bias, π/2)) without the asin and the sin, per
    // direction: x·cos(bias) + sqrt(1 − x²)·sin(bias), or 1 once
    // x ≥ cos(bias) (the bias is in [0, π/2)).
    float bias_cos = cos(pc.angle_bias);
    float bias_sin = sin(pc.angle_bias);
    float ao = 0.0;
    [[unroll]] for (int d = 0; d < DIRECTIONS; ++d) {
        float turn = float(d) * TAU / float(DIRECTIONS);
        vec2 rot = vec2(cos(turn), sin(turn));
        vec2 dir = vkao_rotate(dir0, rot);
        // The surface tangent along this screen direction: where the ray of
        // the next pixel meets the tangent plane, so it follows the samples
        // even under perspective.
        vec2 ndc_q = (vec2(p) + 0.5 + dir) * vkao_inv_size * 2.0 - 1.0;
        vec3 ra = vkao_view_from_ndc(vkao_cam, ndc_q, c.z);
        vec3 rb = vkao_view_from_ndc(vkao_cam, ndc_q, 2.0 * c.z);
        float denom = dot(n, rb - ra);
        vec3 t = abs(denom) > 1e-9 ? ra + (rb - ra) * (dot(n, c.xyz - ra) / denom) - c.xyz : vec3(0.0, 0.0, -vkao_forward);
        float sin_tangent = clamp(sin_elevation(t), -1.0, 1.0);
        float sin_prev = sin_tangent >= bias_cos
            ? 1.0
            : sin_tangent * bias_cos + sqrt(1.0 - sin_tangent * sin_tangent) * bias_sin;
        float dir_ao = 0.0;
        // Unrolled (STEPS is a constant): a rolled loop costs several times
        // more on lavapipe. Steps march outwards, so once one leaves the
        // image every later one does too, and skipping it is the same as
        // stopping there.
        [[unroll]] for (int s = 0; s < STEPS; ++s) {
            vec2 off = dir * (step_px * (float(s) + noise.y + 1.0));
#ifdef LAYERED
            ivec2 t = ivec2(round(vec2(lq) + off / GRID));
            if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, textureSize(layers, 0).xy))) {
                continue;
            }
            vec4 sp = sample_position(t);
#else
            ivec2 q = ivec2(round(vec2(p) + off));
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, vkao_size))) {
                continue;
            }
            vec4 sp = vkao_position_at(q);
#endif
            if (sp.w == 0.0) {
                continue;
            }
            vec3 v = sp.xyz - c.xyz;
            float r2 = dot(v, v);
            if (r2 >= radius * radius) {
                continue;
            }
            float sin_h = -vkao_forward * v.z * inversesqrt(r2);
            if (sin_h > sin_prev) {
                dir_ao += (1.0 - r2 / (radius * radius)) * (sin_h - sin_prev);
                sin_prev = sin_h;
            }
        }
        ao += dir_ao;
    }
    ao = clamp(ao / float(DIRECTIONS) * pc.strength, 0.0, 1.0);
    STORE(vec4(ao));
}
