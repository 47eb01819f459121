// Shared pieces of the CACAO passes. Full-resolution pixel (x, y) lives in
// layer k = (x & 1) + 2·(y & 1) at texel (x >> 1, y >> 1); layer k holds the
// pixels (2i + kx, 2j + ky). Rust twin: reference::cacao.
#ifndef VKAO_CACAO_GLSL
#define VKAO_CACAO_GLSL

ivec2 cacao_layer_offset(int layer) {
    return ivec2(layer & 1, layer >> 1);
}

// Full-resolution pixel of texel q in `layer`, clamped into the image so
// odd sizes repeat their last row / column.
ivec2 cacao_full_pixel(ivec2 q, int layer, ivec2 full_size) {
    return min(q * 2 + cacao_layer_offset(layer), full_size - 1);
}

// Edges to the left, right, top and bottom neighbours (1 = same surface),
// from view depths, tolerant of slopes (after ASSAO).
vec4 cacao_edges(float c, float l, float r, float t, float b) {
    vec4 d = vec4(l, r, t, b) - c;
    vec4 slope_adjusted = d + d.yxwz;
    d = min(abs(d), abs(slope_adjusted));
    return clamp(1.3 - d / (c * 0.040), 0.0, 1.0);
}

// Two bits per direction in one UNORM8 channel.
float cacao_pack_edges(vec4 e) {
    vec4 q = round(clamp(e, 0.0, 1.0) * 3.05);
    return dot(q, vec4(64.0, 16.0, 4.0, 1.0)) / 255.0;
}

vec4 cacao_unpack_edges(float packed) {
    uint v = uint(round(packed * 255.0));
    return vec4(float((v >> 6) & 3u), float((v >> 4) & 3u), float((v >> 2) & 3u), float(v & 3u)) / 3.0;
}

// The i-th of 32 tap directions (unit disc, golden-angle spiral), rotated
// per layer so the four layers sample different directions.
vec2 cacao_tap(int i, int layer) {
    float r = sqrt((float(i) + 0.5) / 32.0);
    float a = float(i) * 2.39996323 + float(layer) * 1.57079633 + 0.3;
    return r * vec2(cos(a), sin(a));
}

#endif
