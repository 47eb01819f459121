#version 460
// Apply: re-interleave the layers to full resolution and write visibility
// (1 − occlusion). Each pixel blends with its four full-resolution
// neighbours (pixels of the other layers) weighted by its depth edges; a
// pixel of a layer the lowest preset skipped is the edge-weighted mean of
// its neighbours, which all belong to computed layers.
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int LAYER_STEP = 1;

layout(set = 0, binding = 0) uniform sampler2DArray ao;

#if defined(OUT_R8)
layout(set = 0, binding = 1, r8) uniform writeonly image2D dst;
#elif defined(OUT_R16F)
layout(set = 0, binding = 1, r16f) uniform writeonly image2D dst;
#else
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D dst;
#endif

bool present(int layer) {
    return LAYER_STEP == 1 || layer == 0 || layer == 3;
}

vec2 texel_of(ivec2 p) {
    int layer = (p.x & 1) + 2 * (p.y & 1);
    return texelFetch(ao, ivec3(p >> 1, layer), 0).rg;
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(dst);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    ivec2 offs[4] = ivec2[4](ivec2(-1, 0), ivec2(1, 0), ivec2(0, -1), ivec2(0, 1));
    int layer = (p.x & 1) + 2 * (p.y & 1);
    float occlusion;
    if (present(layer)) {
        vec2 c = texel_of(p);
        vec4 e = cacao_unpack_edges(c.g);
        float sum = c.r;
        float wsum = 1.0;
        for (int i = 0; i < 4; ++i) {
            ivec2 n = clamp(p + offs[i], ivec2(0), size - 1);
            int nl = (n.x & 1) + 2 * (n.y & 1);
            if (present(nl) && n != p) {
                sum += 0.5 * e[i] * texel_of(n).r;
                wsum += 0.5 * e[i];
            }
        }
        occlusion = sum / wsum;
    } else {
        float sum = 0.0;
        float wsum = 0.0;
        for (int i = 0; i < 4; ++i) {
            ivec2 n = clamp(p + offs[i], ivec2(0), size - 1);
            int nl = (n.x & 1) + 2 * (n.y & 1);
            if (!present(nl)) {
                continue;
            }
            vec2 t = texel_of(n);
            // The neighbour's edge facing back towards this pixel.
            float w = max(cacao_unpack_edges(t.g)[i ^ 1], 0.01);
            sum += w * t.r;
            wsum += w;
        }
        occlusion = wsum > 0.0 ? sum / wsum : 0.0;
    }
#if defined(OUT_ALPHA)
    imageStore(dst, p, vec4(0.0, 0.0, 0.0, 1.0 - occlusion));
#else
    imageStore(dst, p, vec4(1.0 - occlusion));
#endif
}
