#version 460
// Blur passes over the packed AO texel (r = occlusion, gba = normal), shared
// by every technique. KIND selects the filter; the OUT_* define selects what
// is written: the packed texel for a following pass (or, OCCLUSION_R8, the
// occlusion alone for one that reads only red), or the final
// visibility (1 − occlusion) in R8 / R16F red or RGBA8 alpha. Rust twin:
// reference::blur.
//   KIND 0: none (resolve only)
//   KIND 1: bilateral (URP high): 5 bilinear taps of a 9-tap Gaussian along
//           AXIS, weighted by normal similarity smoothstep(0.8, 1, n0·n)
//   KIND 2: bilateral final: centre and four diagonal neighbours, normal
//           weighted
//   KIND 3: 7×7 Gaussian (binomial 1 6 15 20 15 6 1) along AXIS: the centre
//           plus two symmetric pairs of bilinear taps
//   KIND 4: Kawase: the average of four diagonal bilinear taps at
//           ±(ITERATION + 0.5) texels
#include "common/vkao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int KIND = 0;
layout(constant_id = 1) const int AXIS = 0;
layout(constant_id = 2) const int ITERATION = 0;

layout(set = 0, binding = 0) uniform sampler2D src; // bilinear, clamped

#if defined(OUT_R8) || defined(OCCLUSION_R8)
layout(set = 0, binding = 1, r8) uniform writeonly image2D dst;
#elif defined(OUT_R16F)
layout(set = 0, binding = 1, r16f) uniform writeonly image2D dst;
#else
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D dst;
#endif

float normal_weight(vec3 n0, vec4 t) {
    return smoothstep(0.8, 1.0, dot(n0, vkao_unpack_normal(t)));
}

void store(ivec2 p, float occlusion, vec3 n) {
#if defined(OUT_PACKED)
    imageStore(dst, p, vkao_pack_ao(occlusion, n));
#elif defined(OCCLUSION_R8)
    // Occlusion alone, for a following pass that reads only red (the
    // Gaussian's second axis): a quarter of the packed texel's memory.
    imageStore(dst, p, vec4(occlusion));
#elif defined(OUT_ALPHA)
    imageStore(dst, p, vec4(0.0, 0.0, 0.0, 1.0 - occlusion));
#else
    imageStore(dst, p, vec4(1.0 - occlusion));
#endif
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(dst);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    vec2 inv = 1.0 / vec2(textureSize(src, 0));
    vec2 uv = (vec2(p) + 0.5) * inv;
    vec4 t0 = texelFetch(src, p, 0);
    vec3 n0 = vkao_unpack_normal(t0);
    vec2 axis = AXIS == 0 ? vec2(inv.x, 0.0) : vec2(0.0, inv.y);
    float occlusion = t0.r;
    if (KIND == 1) {
        const float offsets[2] = float[2](1.3846153846, 3.2307692308);
        const float weights[2] = float[2](0.3162162162, 0.0702702703);
        float sum = t0.r * 0.2270270270;
        float wsum = 0.2270270270;
        for (int i = 0; i < 2; ++i) {
            vec4 a = texture(src, uv - axis * offsets[i]);
            vec4 b = texture(src, uv + axis * offsets[i]);
            float wa = normal_weight(n0, a) * weights[i];
            float wb = normal_weight(n0, b) * weights[i];
            sum += a.r * wa + b.r * wb;
            wsum += wa + wb;
        }
        occlusion = sum / wsum;
    } else if (KIND == 2) {
        float sum = t0.r;
        float wsum = 1.0;
        for (int i = 0; i < 4; ++i) {
            vec2 o = vec2((i & 1) == 0 ? -1.0 : 1.0, (i & 2) == 0 ? -1.0 : 1.0);
            vec4 t = texture(src, uv + o * inv);
            float w = normal_weight(n0, t);
            sum += t.r * w;
            wsum += w;
        }
        occlusion = sum / wsum;
    } else if (KIND == 3) {
        const float offsets[2] = float[2](1.2857142857, 3.0);
        const float weights[2] = float[2](21.0 / 64.0, 1.0 / 64.0);
        occlusion = t0.r * (20.0 / 64.0);
        for (int i = 0; i < 2; ++i) {
            occlusion += weights[i] * (texture(src, uv - axis * offsets[i]).r + texture(src, uv + axis * offsets[i]).r);
        }
    } else if (KIND == 4) {
        float o = float(ITERATION) + 0.5;
        occlusion = 0.25 * (texture(src, uv + vec2(-o, -o) * inv).r + texture(src, uv + vec2(o, -o) * inv).r
                          + texture(src, uv + vec2(-o, o) * inv).r + texture(src, uv + vec2(o, o) * inv).r);
    }
    store(p, occlusion, n0);
}
