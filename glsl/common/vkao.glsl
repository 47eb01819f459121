// Shared helpers of every vkao compute shader.
#ifndef VKAO_COMMON_GLSL
#define VKAO_COMMON_GLSL

// Sky pixels carry +infinity as linear depth, so later passes can test for
// it without knowing the depth convention.
#define VKAO_SKY uintBitsToFloat(0x7f800000u)

// NDC of the centre of pixel p, Vulkan convention (y down, origin top-left).
vec2 vkao_pixel_ndc(ivec2 p, vec2 inv_size) {
    return (vec2(p) + 0.5) * inv_size * 2.0 - 1.0;
}

#endif
