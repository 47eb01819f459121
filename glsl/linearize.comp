#version 460
// Hardware depth -> distance along the view axis. The inverse projection's z
// and w rows make this right for any projection (standard, reversed-Z,
// infinite far, orthographic, jittered) without knowing its convention.
#include "common/vkao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D depth_in;
layout(set = 0, binding = 1, OUT_FORMAT) uniform writeonly image2D linear_out;

layout(push_constant) uniform Params {
    vec4 inv_row_z;
    vec4 inv_row_w;
    vec2 inv_size;
    float forward;   // sign of view-space z in front of the camera
    float sky_depth; // 1 for standard depth, 0 for reversed-Z
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(linear_out)))) {
        return;
    }
    float d = texelFetch(depth_in, p, 0).r;
    bool sky = vkao_depth_is_sky(d, pc.sky_depth);
    float linear_depth = VKAO_SKY;
    if (!sky) {
        vec4 ndc = vec4(vkao_pixel_ndc(p, pc.inv_size), d, 1.0);
        linear_depth = pc.forward * dot(pc.inv_row_z, ndc) / dot(pc.inv_row_w, ndc);
    }
    imageStore(linear_out, p, vec4(linear_depth));
}
