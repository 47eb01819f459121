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

// 32 tap directions in the unit disc: a golden-angle spiral, r = sqrt((i + 0.5) / 32),
// angle = 2.39996323 i + 0.3 (a table, because per-pixel sin/cos dominate the
// cost on lavapipe). Rust twin: reference::cacao::TAPS.
const vec2 CACAO_TAPS[32] = vec2[32](
    vec2(0.11941706, 0.03694003),
    vec2(-0.19573396, 0.09253766),
    vec2(0.10562896, -0.25878084),
    vec2(0.11467307, 0.31020169),
    vec2(-0.33347191, -0.17152691),
    vec2(0.39993694, -0.10920367),
    vec2(-0.24039913, 0.38122599),
    vec2(-0.08620407, -0.47638625),
    vec2(0.41024543, 0.31196744),
    vec2(-0.54258412, 0.04977425),
    vec2(0.38526764, -0.42390311),
    vec2(0.00236316, 0.59947428),
    vec2(-0.42399485, -0.45918772),
    vec2(0.64725089, 0.05423362),
    vec2(-0.53259018, 0.41167062),
    vec2(0.11852298, -0.68580413),
    vec2(0.38779387, 0.60435165),
    vec2(-0.71490717, -0.18916327),
    vec2(0.67338054, -0.35310572),
    vec2(-0.26489185, 0.73430736),
    vec2(-0.30830821, -0.73862781),
    vec2(0.74377586, 0.34448871),
    vec2(-0.79909545, 0.25410917),
    vec2(0.42675851, -0.74313671),
    vec2(0.19124685, 0.85384404),
    vec2(-0.73228496, -0.51052300),
    vec2(0.90200000, -0.12050312),
    vec2(-0.59461941, 0.71119811),
    vec2(-0.04270955, -0.94276237),
    vec2(0.67994335, 0.67790268),
    vec2(-0.97540932, -0.04125109),
    vec2(0.75924997, -0.63868183)
);

// The i-th tap, rotated by a quarter turn per layer so the four layers
// sample different directions.
vec2 cacao_tap(int i, int layer) {
    vec2 t = CACAO_TAPS[i];
    int r = layer & 3;
    return r == 0 ? t : r == 1 ? vec2(-t.y, t.x) : r == 2 ? -t : vec2(t.y, -t.x);
}

#endif
