// Shared helpers of every vkao compute shader.
#ifndef VKAO_COMMON_GLSL
#define VKAO_COMMON_GLSL

// Sky pixels carry +infinity as linear depth, so later passes can test for
// it without knowing the depth convention.
#define VKAO_SKY uintBitsToFloat(0x7f800000u)

// v turned by the angle whose (cos, sin) is `turn`: a sequence of evenly
// spaced directions from one cos/sin pair and constant turns, instead of a
// cos and a sin per direction (each a long polynomial on lavapipe).
vec2 vkao_rotate(vec2 v, vec2 turn) {
    return vec2(v.x * turn.x - v.y * turn.y, v.x * turn.y + v.y * turn.x);
}

// NDC of the centre of pixel p, Vulkan convention (y down, origin top-left).
vec2 vkao_pixel_ndc(ivec2 p, vec2 inv_size) {
    return (vec2(p) + 0.5) * inv_size * 2.0 - 1.0;
}

// Interleaved gradient noise (Jimenez 2014); Rust twin ao::interleaved_gradient_noise.
// `precise` keeps the compiler from fusing into FMAs, so the CPU twin agrees.
float vkao_ign(vec2 p) {
    precise float inner = 0.06711056 * p.x + 0.00583715 * p.y;
    precise float outer = 52.9829189 * fract(inner);
    return fract(outer);
}

// Packed AO texel shared by every technique and blur: r = occlusion
// (0 = none), gba = view-space normal * 0.5 + 0.5 (zero normal = unknown).
vec4 vkao_pack_ao(float occlusion, vec3 n) {
    return vec4(occlusion, n * 0.5 + 0.5);
}

vec3 vkao_unpack_normal(vec4 t) {
    return t.gba * 2.0 - 1.0;
}

// Whether hardware depth d is sky: the cleared value (`sky_depth` 1 for
// standard depth, 0 for reversed-Z) or anything no depth test can leave
// (NaN, infinities, values outside [0, 1]), so hostile input reads as
// empty space instead of poisoning the neighbours' sums. Rust twin:
// vkao::ao::Camera::is_sky.
bool vkao_depth_is_sky(float d, float sky_depth) {
    if (isnan(d) || isinf(d) || d < 0.0 || d > 1.0) {
        return true;
    }
    return sky_depth > 0.5 ? d >= 1.0 : d <= 0.0;
}

#endif
