#version 460
// Edge-aware 3×3 blur of one layer: neighbours weighted by the centre's
// depth edges (corners by the product of the two edges they lie between),
// loosened by 1 − sharpness. Keeps the edges channel.
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int LAYER_STEP = 1;

layout(set = 0, binding = 0) uniform sampler2DArray src;
layout(set = 0, binding = 1, rg8) uniform writeonly image2DArray dst;

layout(push_constant) uniform Params {
    float sharpness;
} pc;

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    int layer = int(gl_GlobalInvocationID.z) * LAYER_STEP;
    ivec2 size = textureSize(src, 0).xy;
    if (any(greaterThanEqual(q, size))) {
        return;
    }
    vec2 c = texelFetch(src, ivec3(q, layer), 0).rg;
    vec4 e = clamp(cacao_unpack_edges(c.g) + (1.0 - pc.sharpness), 0.0, 1.0);
    // left, right, top, bottom
    ivec2 offs[4] = ivec2[4](ivec2(-1, 0), ivec2(1, 0), ivec2(0, -1), ivec2(0, 1));
    float sum = c.r;
    float wsum = 1.0;
    for (int i = 0; i < 4; ++i) {
        sum += e[i] * texelFetch(src, ivec3(clamp(q + offs[i], ivec2(0), size - 1), layer), 0).r;
        wsum += e[i];
    }
    // corners: top-left, top-right, bottom-left, bottom-right
    for (int i = 0; i < 4; ++i) {
        ivec2 o = ivec2((i & 1) == 0 ? -1 : 1, (i & 2) == 0 ? -1 : 1);
        float w = e[(i & 1) == 0 ? 0 : 1] * e[(i & 2) == 0 ? 2 : 3];
        sum += w * texelFetch(src, ivec3(clamp(q + o, ivec2(0), size - 1), layer), 0).r;
        wsum += w;
    }
    imageStore(dst, ivec3(q, layer), vec4(sum / wsum, c.g, 0.0, 0.0));
}
