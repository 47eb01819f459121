#version 460
// Half-resolution evaluation's last pass: the half-resolution visibility
// to full resolution. Each pixel blends the 2×2 half-resolution texels
// around it bilinearly, each weighed down by how far its depth is from the
// pixel's own (a relative difference of UPSAMPLE_DEPTH_SCALE halves it),
// and takes the texel of nearest depth where none is close: an edge the
// half-resolution grid stepped over. (One bilinear sample where all four
// are close, and a fetch elsewhere, measured slower on lavapipe.)
#include "common/vkao.glsl"
#include "common/camera.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D half_vis;   // half-resolution visibility
layout(set = 0, binding = 1) uniform sampler2D half_depth; // hardware depth of the half-resolution texels
layout(set = 0, binding = 2) uniform sampler2D depth_tex;  // full-resolution hardware depth

#if defined(OUT_R8)
layout(set = 0, binding = 3, r8) uniform writeonly image2D dst;
#elif defined(OUT_R16F)
layout(set = 0, binding = 3, r16f) uniform writeonly image2D dst;
#else
layout(set = 0, binding = 3, rgba8) uniform writeonly image2D dst;
#endif

layout(push_constant) uniform Params {
    vec4 camera_zw; // P22, P23, P32, P33 (vkao::ao::Camera::shader_coefficients)
    float sky_depth;
    float forward;
} pc;

// Below this much bilinear weight left after the depth test, no texel is
// on the pixel's surface.
const float UPSAMPLE_MIN_WEIGHT = 0.05;
// Relative depth difference at which a texel's weight halves.
const float UPSAMPLE_DEPTH_SCALE = 0.02;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst)))) {
        return;
    }
    VkaoCamera cam = VkaoCamera(vec3(0.0), vec3(0.0), pc.camera_zw);
    float d = texelFetch(depth_tex, p, 0).r;
    bool sky = vkao_depth_is_sky(d, pc.sky_depth);
    float z = pc.forward * vkao_view_z(cam, d);
    // This pixel's centre in half-resolution texel space, and the 2×2
    // texels around it from one gather each (order (i0, j1), (i1, j1),
    // (i1, j0), (i0, j0); the sampler clamps at the edges).
    vec2 hp = (vec2(p) + 0.5) * 0.5 - 0.5;
    vec2 base = floor(hp);
    vec2 f = hp - base;
    vec2 uv = (base + 1.0) / vec2(textureSize(half_vis, 0));
    vec4 vis = textureGather(half_vis, uv, 0);
    vec4 hd = textureGather(half_depth, uv, 0);
    vec4 hz = pc.forward * vkao_view_z(cam, hd);
    vec4 dz = abs(hz - z) / max(z, 1e-6);
    for (int i = 0; i < 4; ++i) {
        bool half_sky = vkao_depth_is_sky(hd[i], pc.sky_depth);
        if (sky || half_sky) {
            dz[i] = sky == half_sky ? 0.0 : VKAO_SKY;
        }
    }
    vec4 r = dz / UPSAMPLE_DEPTH_SCALE;
    vec4 bilinear = vec4((1.0 - f.x) * f.y, f.x * f.y, f.x * (1.0 - f.y), (1.0 - f.x) * (1.0 - f.y));
    vec4 w = bilinear / (1.0 + r * r);
    float weight_sum = w.x + w.y + w.z + w.w;
    float nearest = vis.w;
    float best = dz.w;
    for (int i = 0; i < 3; ++i) {
        if (dz[i] < best) {
            best = dz[i];
            nearest = vis[i];
        }
    }
    float v = weight_sum > UPSAMPLE_MIN_WEIGHT ? dot(w, vis) / weight_sum : nearest;
#if defined(OUT_ALPHA)
    imageStore(dst, p, vec4(0.0, 0.0, 0.0, v));
#else
    imageStore(dst, p, vec4(v));
#endif
}
