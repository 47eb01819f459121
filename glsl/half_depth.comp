#version 460
// Half-resolution evaluation's first pass: the input depth at the top-left
// texel of every 2×2 block, which the technique then reads as its depth
// (point-sampled, never averaged: an average of two surfaces is neither).

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D depth_tex;       // full-resolution hardware depth
layout(set = 0, binding = 1, r32f) uniform writeonly image2D dst; // half-resolution hardware depth

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst)))) {
        return;
    }
    ivec2 q = min(2 * p, textureSize(depth_tex, 0) - 1);
    imageStore(dst, p, vec4(texelFetch(depth_tex, q, 0).r));
}
