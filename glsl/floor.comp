#version 460
// The benchmark's floor: the cheapest full-screen pass an AO technique could
// be, one texelFetch of an R32F depth image and one R8 store per pixel.
// Every technique's time is reported as a ratio to this pass in the same run.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D depth_in;
layout(set = 0, binding = 1, r8) uniform writeonly image2D floor_out;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(floor_out)))) {
        return;
    }
    // fract keeps the value in range and depends on the fetch, so neither
    // the read nor the write can be optimised away.
    imageStore(floor_out, p, vec4(fract(texelFetch(depth_in, p, 0).r)));
}
