#version 460
// HBAO's cross-bilateral blur: a separable Gaussian (9 taps per axis) whose
// weights also fall with the view-distance difference to the centre,
// exp(−(Δz · sharpness / z)²), so AO does not bleed across depth edges.
// The view distance of a tap comes ready-made, never rebuilt from depth
// (that cost a depth fetch and a division per tap):
//   DIST_PACKED: the green channel of the input itself (the horizon pass's
//                RG16F (occlusion, distance)), one fetch per tap;
//   DIST_IMAGE:  the green channel of `distance_in` (that same RG16F image)
//                beside R8 occlusion;
//   DIST_LAYERS: the de-interleaved view-distance layers (CACAO's prepare
//                node) beside R8 occlusion.
// Without an OUT_* define it writes occlusion (R8) for the second axis; the
// OUT_* variants write visibility.
#extension GL_EXT_control_flow_attributes : require
#include "common/vkao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int AXIS = 0;

layout(set = 0, binding = 0) uniform sampler2D ao_in;
#if defined(DIST_IMAGE)
layout(set = 0, binding = 1) uniform sampler2D distance_in;
#elif defined(DIST_LAYERS)
layout(set = 0, binding = 1) uniform sampler2DArray distance_in;
#endif
#if defined(OUT_R16F)
layout(set = 0, binding = 2, r16f) uniform writeonly image2D dst;
#elif defined(OUT_ALPHA)
layout(set = 0, binding = 2, rgba8) uniform writeonly image2D dst;
#else
layout(set = 0, binding = 2, r8) uniform writeonly image2D dst;
#endif

layout(push_constant) uniform Params {
    float sharpness;
} pc;

// (occlusion, view distance) of texel q.
vec2 texel_at(ivec2 q) {
#if defined(DIST_PACKED)
    return texelFetch(ao_in, q, 0).rg;
#elif defined(DIST_IMAGE)
    return vec2(texelFetch(ao_in, q, 0).r, texelFetch(distance_in, q, 0).g);
#else
    int layer = (q.x & 1) + 2 * (q.y & 1);
    return vec2(texelFetch(ao_in, q, 0).r, texelFetch(distance_in, ivec3(q >> 1, layer), 0).r);
#endif
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = textureSize(ao_in, 0);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    float z0 = texel_at(p).y;
    // One division per pixel instead of one per tap (lavapipe keeps them).
    float sharpness_over_z0 = pc.sharpness / z0;
    float sum = 0.0;
    float wsum = 0.0;
    [[unroll]] for (int i = -4; i <= 4; ++i) {
        ivec2 q = clamp(p + (AXIS == 0 ? ivec2(i, 0) : ivec2(0, i)), ivec2(0), size - 1);
        vec2 t = texel_at(q);
        float z = t.y;
        float dz = isinf(z0) || isinf(z) ? (isinf(z0) == isinf(z) ? 0.0 : 1e30) : (z - z0) * sharpness_over_z0;
        float w = exp(-float(i * i) / (2.0 * 2.0 * 2.0) - dz * dz);
        sum += w * t.x;
        wsum += w;
    }
    float ao = sum / wsum;
#if defined(OUT_ALPHA)
    imageStore(dst, p, vec4(0.0, 0.0, 0.0, 1.0 - ao));
#elif defined(OUT_R8) || defined(OUT_R16F)
    imageStore(dst, p, vec4(1.0 - ao));
#else
    imageStore(dst, p, vec4(ao));
#endif
}
