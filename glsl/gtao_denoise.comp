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
    float final_value_power; // applied on the final pass, to the denoised mean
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
    // Two gathers at the centre's top-left and bottom-right corners bring
    // seven of the nine texels (the sampler clamps to the edge, as the
    // clamped fetches did); the other two corners are fetched. Gather
    // order: (i0, j1), (i1, j1), (i1, j0), (i0, j0).
    vec2 inv = 1.0 / vec2(size);
    vec4 tl = textureGather(src, vec2(p) * inv, 0);       // (-1,0) (0,0) (0,-1) (-1,-1)
    vec4 br = textureGather(src, vec2(p + 1) * inv, 0);   // (0,1) (1,1) (1,0) (0,0)
    float top_right = texelFetch(src, clamp(p + ivec2(1, -1), ivec2(0), size - 1), 0).r;
    float bottom_left = texelFetch(src, clamp(p + ivec2(-1, 1), ivec2(0), size - 1), 0).r;
    // left, right, top, bottom; then the corners top-left, top-right,
    // bottom-left, bottom-right, in the order the sums always took.
    vec4 sides = vec4(tl.x, br.z, tl.z, br.x);
    vec4 corners = vec4(tl.w, top_right, bottom_left, br.y);
    float sum = c.r * pc.blur_beta;
    float wsum = pc.blur_beta;
    for (int i = 0; i < 4; ++i) {
        sum += e[i] * sides[i];
        wsum += e[i];
    }
    for (int i = 0; i < 4; ++i) {
        float w = 0.5 * e[(i & 1) == 0 ? 0 : 1] * e[(i & 2) == 0 ? 2 : 3];
        sum += w * corners[i];
        wsum += w;
    }
    float vis = sum / wsum;
#if defined(OUT_R8) || defined(OUT_R16F) || defined(OUT_ALPHA)
    // The horizon pass stores visibility halved and unclamped: clamp and
    // raise to the final power only now, so neither biases the mean.
    vis = max(pow(clamp(2.0 * vis, 0.0, 1.0), pc.final_value_power), 0.03);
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
