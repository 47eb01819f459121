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
    // Two gathers at the centre's top-left and bottom-right corners bring
    // seven of the nine texels (the sampler clamps to the edge, as the
    // clamped fetches did); the other two corners are fetched. Gather
    // order: (i0, j1), (i1, j1), (i1, j0), (i0, j0).
    vec2 inv = 1.0 / vec2(size);
    vec4 tl = textureGather(src, vec3(vec2(q) * inv, float(layer)), 0);     // (-1,0) (0,0) (0,-1) (-1,-1)
    vec4 br = textureGather(src, vec3(vec2(q + 1) * inv, float(layer)), 0); // (0,1) (1,1) (1,0) (0,0)
    float top_right = texelFetch(src, ivec3(clamp(q + ivec2(1, -1), ivec2(0), size - 1), layer), 0).r;
    float bottom_left = texelFetch(src, ivec3(clamp(q + ivec2(-1, 1), ivec2(0), size - 1), layer), 0).r;
    // left, right, top, bottom; then the corners top-left, top-right,
    // bottom-left, bottom-right, in the order the sums always took.
    vec4 sides = vec4(tl.x, br.z, tl.z, br.x);
    vec4 corners = vec4(tl.w, top_right, bottom_left, br.y);
    float sum = c.r;
    float wsum = 1.0;
    for (int i = 0; i < 4; ++i) {
        sum += e[i] * sides[i];
        wsum += e[i];
    }
    for (int i = 0; i < 4; ++i) {
        float w = e[(i & 1) == 0 ? 0 : 1] * e[(i & 2) == 0 ? 2 : 3];
        sum += w * corners[i];
        wsum += w;
    }
    imageStore(dst, ivec3(q, layer), vec4(sum / wsum, c.g, 0.0, 0.0));
}
