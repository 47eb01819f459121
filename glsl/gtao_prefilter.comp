#version 460
// GTAO's depth pyramid: view distance (R16F) in five MIP levels. Level 0 is
// linearised hardware depth; each further level averages a 2×2 block with
// weights that favour the farther samples, so a near silhouette is not
// smeared into the background as a halo (after XeGTAO's MIP filter).
#include "common/vkao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

// Level 0 reads hardware depth; the others read the previous level.
layout(constant_id = 0) const bool FIRST_LEVEL = true;

layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, r16f) uniform writeonly image2D dst;

layout(push_constant) uniform Params {
    vec4 inv_row_z;
    vec4 inv_row_w;
    vec2 inv_size;   // of level 0
    float forward;
    float sky_depth;
    float falloff;   // distance over which a nearer sample's weight drops to zero
} pc;

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(q, imageSize(dst)))) {
        return;
    }
    if (FIRST_LEVEL) {
        float d = texelFetch(src, q, 0).r;
        bool sky = vkao_depth_is_sky(d, pc.sky_depth);
        float z = VKAO_SKY;
        if (!sky) {
            vec4 ndc = vec4(vkao_pixel_ndc(q, pc.inv_size), d, 1.0);
            z = pc.forward * dot(pc.inv_row_z, ndc) / dot(pc.inv_row_w, ndc);
        }
        imageStore(dst, q, vec4(z));
        return;
    }
    ivec2 limit = textureSize(src, 0) - 1;
    float z[4];
    float far_z = 0.0;
    bool any_finite = false;
    for (int i = 0; i < 4; ++i) {
        z[i] = texelFetch(src, min(q * 2 + ivec2(i & 1, i >> 1), limit), 0).r;
        if (!isinf(z[i])) {
            far_z = max(far_z, z[i]);
            any_finite = true;
        }
    }
    float sum = 0.0;
    float wsum = 0.0;
    for (int i = 0; i < 4; ++i) {
        if (!isinf(z[i])) {
            float w = clamp(1.0 - (far_z - z[i]) / pc.falloff, 0.0, 1.0);
            sum += w * z[i];
            wsum += w;
        }
    }
    imageStore(dst, q, vec4(any_finite ? sum / wsum : VKAO_SKY));
}
