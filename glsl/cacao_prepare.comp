#version 460
// De-interleave: hardware depth to view-space distance (R16F, the linearize
// node's math) in four half-resolution layers, or only layers 0 and 3 (the
// checkerboard of the lowest preset; dispatch z picks the layers).
#include "common/vkao.glsl"
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D depth_in;
layout(set = 0, binding = 1, r16f) uniform writeonly image2DArray layers_out;

layout(push_constant) uniform Params {
    vec4 inv_row_z;
    vec4 inv_row_w;
    vec2 inv_size;
    float forward;
    float sky_depth;
    int layer_step; // 1: layers 0,1,2,3; 3: layers 0 and 3
    int stride;     // 1: full resolution; 2: half resolution (every other pixel)
} pc;

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    int layer = int(gl_GlobalInvocationID.z) * pc.layer_step;
    if (any(greaterThanEqual(q, imageSize(layers_out).xy))) {
        return;
    }
    ivec2 size = textureSize(depth_in, 0);
    ivec2 ao_size = (size + pc.stride - 1) / pc.stride;
    ivec2 p = min(cacao_full_pixel(q, layer, ao_size) * pc.stride, size - 1);
    float d = texelFetch(depth_in, p, 0).r;
    bool sky = vkao_depth_is_sky(d, pc.sky_depth);
    float z = VKAO_SKY;
    if (!sky) {
        vec4 ndc = vec4(vkao_pixel_ndc(p, pc.inv_size), d, 1.0);
        z = pc.forward * dot(pc.inv_row_z, ndc) / dot(pc.inv_row_w, ndc);
    }
    imageStore(layers_out, ivec3(q, layer), vec4(z));
}
