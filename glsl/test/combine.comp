#version 460
// out = wa * a + wb * b: joins two branches of a frame-graph test.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D a;
layout(set = 0, binding = 1) uniform sampler2D b;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D dst;

// A specialization constant, so tests see specialization reach the shader.
layout(constant_id = 0) const float EXTRA = 0.0;

layout(push_constant) uniform Params {
    float wa;
    float wb;
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst)))) {
        return;
    }
    imageStore(dst, p, vec4(pc.wa * texelFetch(a, p, 0).r + pc.wb * texelFetch(b, p, 0).r + EXTRA));
}
