#version 460
// One depth MIP level per layer: the mean of the finite depths of each 2×2
// block (sky where all four are sky), so far taps read a filtered depth
// without sky averaged into halos.
#include "common/vkao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2DArray src; // the previous mip only
layout(set = 0, binding = 1, r16f) uniform writeonly image2DArray dst;

layout(push_constant) uniform Params {
    int layer_step;
} pc;

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    int layer = int(gl_GlobalInvocationID.z) * pc.layer_step;
    if (any(greaterThanEqual(q, imageSize(dst).xy))) {
        return;
    }
    ivec2 limit = textureSize(src, 0).xy - 1;
    float sum = 0.0;
    float n = 0.0;
    for (int i = 0; i < 4; ++i) {
        float z = texelFetch(src, ivec3(min(q * 2 + ivec2(i & 1, i >> 1), limit), layer), 0).r;
        if (!isinf(z)) {
            sum += z;
            n += 1.0;
        }
    }
    imageStore(dst, ivec3(q, layer), vec4(n > 0.0 ? sum / n : VKAO_SKY));
}
