#version 460
// The importance map's two blurs: each texel becomes the larger of itself
// and its 3×3 mean, so important regions grow soft borders instead of
// ending in sharp edges. The second (COUNT) also adds every texel to the
// load counter, which scales the adaptive pass's budget.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, r8) uniform writeonly image2D dst;
#ifdef COUNT
layout(set = 0, binding = 2) buffer LoadCounter { uint load_sum; };
#endif

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = textureSize(src, 0);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    float sum = 0.0;
    for (int i = 0; i < 9; ++i) {
        sum += texelFetch(src, clamp(p + ivec2(i % 3 - 1, i / 3 - 1), ivec2(0), size - 1), 0).r;
    }
    float v = max(texelFetch(src, p, 0).r, sum / 9.0);
    imageStore(dst, p, vec4(v));
#ifdef COUNT
    atomicAdd(load_sum, uint(round(v * 255.0)));
#endif
}
