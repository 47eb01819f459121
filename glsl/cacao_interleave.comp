#version 460
// Re-interleave a layered R16F (or, with R8_LAYERS, R8) image to full
// resolution without filtering:
// the exact inverse of cacao_prepare's de-interleave (tests and debug views).
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2DArray layers_in;
#ifdef R8_LAYERS
layout(set = 0, binding = 1, r8) uniform writeonly image2D full_out;
#else
layout(set = 0, binding = 1, r16f) uniform writeonly image2D full_out;
#endif

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(full_out)))) {
        return;
    }
    int layer = (p.x & 1) + 2 * (p.y & 1);
    imageStore(full_out, p, texelFetch(layers_in, ivec3(p >> 1, layer), 0));
}
