#version 460
// out = scale * in + bias: a small, exactly checkable pass for frame-graph tests.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D dst;

layout(push_constant) uniform Params {
    float scale;
    float bias;
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst)))) {
        return;
    }
    imageStore(dst, p, vec4(pc.scale * texelFetch(src, p, 0).r + pc.bias));
}
