#version 460
// Half-resolution output: a bilateral 5×5 upsample of the half-resolution
// visibility to full resolution. Each full-resolution pixel weighs the 5×5
// half-resolution texels around it by distance and by how close their view
// distance (from the de-interleaved layers) is to its own.
#include "common/vkao.glsl"
#include "common/camera.glsl"
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D half_vis;       // half-resolution visibility
layout(set = 0, binding = 1) uniform sampler2DArray layers;    // view distance of the half-resolution pixels
layout(set = 0, binding = 2) uniform sampler2D depth_tex;      // full-resolution hardware depth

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

float half_distance(ivec2 h) {
    int layer = (h.x & 1) + 2 * (h.y & 1);
    return texelFetch(layers, ivec3(h >> 1, layer), 0).r;
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(dst);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    ivec2 hsize = textureSize(half_vis, 0);
    float d = texelFetch(depth_tex, p, 0).r;
    bool sky = vkao_depth_is_sky(d, pc.sky_depth);
    VkaoCamera cam = VkaoCamera(vec3(0.0), vec3(0.0), pc.camera_zw);
    float z = sky ? VKAO_SKY : pc.forward * vkao_view_z(cam, d);
    // Position of this pixel's centre in half-resolution texel space.
    vec2 hp = (vec2(p) + 0.5) * 0.5 - 0.5;
    ivec2 base = ivec2(floor(hp + 0.5));
    float sum = 0.0;
    float wsum = 0.0;
    float nearest = 1.0;
    float best = 1e30;
    for (int j = -2; j <= 2; ++j) {
        for (int i = -2; i <= 2; ++i) {
            ivec2 h = clamp(base + ivec2(i, j), ivec2(0), hsize - 1);
            float hz = half_distance(h);
            float v = texelFetch(half_vis, h, 0).r;
            vec2 dxy = vec2(h) - hp;
            float dz = sky || isinf(hz) ? (sky == isinf(hz) ? 0.0 : 1e30) : abs(hz - z) / max(z, 1e-6);
            if (dz < best) {
                best = dz;
                nearest = v;
            }
            float w = exp(-dot(dxy, dxy) / (2.0 * 1.5 * 1.5)) * exp(-(dz / 0.02) * (dz / 0.02));
            sum += w * v;
            wsum += w;
        }
    }
    float vis = wsum > 1e-6 ? sum / wsum : nearest;
#if defined(OUT_ALPHA)
    imageStore(dst, p, vec4(0.0, 0.0, 0.0, vis));
#else
    imageStore(dst, p, vec4(vis));
#endif
}
