#version 460
// GTAO's edge-aware spatial denoise: a 3×3 kernel whose neighbours are
// weighted by the centre's packed depth edges (corners by the product of the
// two edges they lie between). Intermediate passes keep (visibility / 2,
// edges); the last clamps, applies the final power and writes the
// visibility into the output format.
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D src;

#if defined(OUT_R8)
layout(set = 0, binding = 1, r8) uniform writeonly image2D dst;
#elif defined(OUT_R16F)
layout(set = 0, binding = 1, r16f) uniform writeonly image2D dst;
#elif defined(OUT_ALPHA)
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D dst;
#else
layout(set = 0, binding = 1, rg8) uniform writeonly image2D dst;
#endif

layout(push_constant) uniform Params {
    float blur_beta;   // how strongly neighbours count against the centre
    float albedo;      // multi-bounce albedo on the final pass; negative: off
    float final_power; // applied on the final pass, to the denoised mean
} pc;

// Jimenez et al. 2016: light bouncing off nearby surfaces of albedo ρ
// brightens the occlusion, fitted as a cubic in the visibility.
float multi_bounce(float v, float rho) {
    float a = 2.0404 * rho - 0.3324;
    float b = -4.7951 * rho + 0.6417;
    float c = 2.7552 * rho + 0.6903;
    return max(v, ((v * a + b) * v + c) * v);
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = textureSize(src, 0);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    vec2 c = texelFetch(src, p, 0).rg;
    vec4 e = cacao_unpack_edges(c.g);
    ivec2 offs[4] = ivec2[4](ivec2(-1, 0), ivec2(1, 0), ivec2(0, -1), ivec2(0, 1));
    float sum = c.r * pc.blur_beta;
    float wsum = pc.blur_beta;
    for (int i = 0; i < 4; ++i) {
        sum += e[i] * texelFetch(src, clamp(p + offs[i], ivec2(0), size - 1), 0).r;
        wsum += e[i];
    }
    for (int i = 0; i < 4; ++i) {
        ivec2 o = ivec2((i & 1) == 0 ? -1 : 1, (i & 2) == 0 ? -1 : 1);
        float w = 0.5 * e[(i & 1) == 0 ? 0 : 1] * e[(i & 2) == 0 ? 2 : 3];
        sum += w * texelFetch(src, clamp(p + o, ivec2(0), size - 1), 0).r;
        wsum += w;
    }
    float vis = sum / wsum;
#if defined(OUT_R8) || defined(OUT_R16F) || defined(OUT_ALPHA)
    // The horizon pass stores visibility halved and unclamped: clamp and
    // raise to the final power only now, so neither biases the mean.
    vis = max(pow(clamp(2.0 * vis, 0.0, 1.0), pc.final_power), 0.03);
    if (pc.albedo >= 0.0) {
        vis = multi_bounce(vis, pc.albedo);
    }
#endif
#if defined(OUT_ALPHA)
    imageStore(dst, p, vec4(0.0, 0.0, 0.0, vis));
#elif defined(OUT_R8) || defined(OUT_R16F)
    imageStore(dst, p, vec4(vis));
#else
    imageStore(dst, p, vec4(vis, c.g, 0.0, 0.0));
#endif
}
