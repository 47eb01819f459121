#version 460
// HBAO's cross-bilateral blur: a separable Gaussian (9 taps per axis) whose
// weights also fall with the view-distance difference to the centre,
// exp(−(Δz · sharpness / z)²), so AO does not bleed across depth edges.
// It reads (occlusion, view distance) texels (RG16F, what the horizon pass
// writes), one fetch per tap; with FROM_DEPTH it reads R8 occlusion and
// rebuilds the distance from depth (after the layered horizon pass, whose
// layers hold no distance). OUT_PACKED writes (occlusion, distance) for the
// second axis; the other outputs write visibility.
#extension GL_EXT_control_flow_attributes : require
#include "common/vkao.glsl"
#include "common/camera.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int AXIS = 0;

layout(set = 0, binding = 0) uniform sampler2D ao_in;
#ifdef FROM_DEPTH
layout(set = 0, binding = 1) uniform sampler2D depth_tex;
#endif
#if defined(OUT_PACKED)
layout(set = 0, binding = 2, rg16f) uniform writeonly image2D dst;
#elif defined(OUT_R8)
layout(set = 0, binding = 2, r8) uniform writeonly image2D dst;
#elif defined(OUT_R16F)
layout(set = 0, binding = 2, r16f) uniform writeonly image2D dst;
#elif defined(OUT_ALPHA)
layout(set = 0, binding = 2, rgba8) uniform writeonly image2D dst;
#endif

layout(push_constant) uniform Params {
    vec4 pzw;
    float sky_depth;
    float forward;
    float sharpness;
} pc;

// (occlusion, view distance) of texel q.
vec2 texel_at(ivec2 q) {
#ifdef FROM_DEPTH
    float d = texelFetch(depth_tex, q, 0).r;
    bool sky = vkao_depth_is_sky(d, pc.sky_depth);
    float z = sky ? VKAO_SKY : pc.forward * vkao_view_z(VkaoCamera(vec4(0.0), vec4(0.0), pc.pzw), d);
    return vec2(texelFetch(ao_in, q, 0).r, z);
#else
    return texelFetch(ao_in, q, 0).rg;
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
#if defined(OUT_PACKED)
    imageStore(dst, p, vec4(ao, z0, 0.0, 0.0));
#elif defined(OUT_ALPHA)
    imageStore(dst, p, vec4(0.0, 0.0, 0.0, 1.0 - ao));
#else
    imageStore(dst, p, vec4(1.0 - ao));
#endif
}
