#version 460
// Temporal GTAO: a running mean, over a window of one full slice cycle, of
// the per-frame slice's (visibility · |n̂|, |n̂|), read from the history at
// the pixel's previous position (motion vectors) and restarted where the
// history saw another surface (disocclusion: its view distance differs by
// more than the tolerance) or lies off screen. After one cycle with a still
// camera the mean is exactly the full-directional result.
#include "common/vkao.glsl"
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D current;   // (vis·w, w)
layout(set = 0, binding = 1) uniform sampler2D history;   // (mean vis·w, mean w, distance, frames)
#ifdef MOTION
layout(set = 0, binding = 2) uniform sampler2D motion;    // pixels from the previous frame to this one
#endif
layout(set = 0, binding = 3, rgba16f) uniform writeonly image2D history_out;
layout(set = 0, binding = 4, rg8) uniform writeonly image2D ao_out;
layout(set = 0, binding = 5) uniform sampler2D distance_tex; // the depth pyramid's level 0

layout(push_constant) uniform Params {
    float window;        // frames of the running mean (the slice cycle)
    float tolerance;     // relative distance change that rejects history
    float reset;         // 1 on the first frame: no history yet
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = textureSize(current, 0);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    vec2 cur = texelFetch(current, p, 0).rg;
    ivec2 lim = size - 1;
    float dist = texelFetch(distance_tex, p, 0).r;
    vec4 c = vec4(cur, dist, 0.0);
    float edges = cacao_pack_edges(isinf(dist) ? vec4(0.0) : cacao_edges(dist,
        texelFetch(distance_tex, clamp(p + ivec2(-1, 0), ivec2(0), lim), 0).r,
        texelFetch(distance_tex, clamp(p + ivec2(1, 0), ivec2(0), lim), 0).r,
        texelFetch(distance_tex, clamp(p + ivec2(0, -1), ivec2(0), lim), 0).r,
        texelFetch(distance_tex, clamp(p + ivec2(0, 1), ivec2(0), lim), 0).r));
    vec2 prev_pos = vec2(p);
#ifdef MOTION
    prev_pos -= texelFetch(motion, p, 0).rg;
#endif
    ivec2 q = ivec2(round(prev_pos));
    vec4 mean = vec4(c.r, c.g, c.b, 1.0);
    bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size));
    if (pc.reset < 0.5 && inside && !isinf(c.b)) {
        vec4 h = texelFetch(history, q, 0);
        bool same_surface = !isinf(h.b) && abs(h.b - c.b) <= pc.tolerance * c.b;
        if (same_surface && h.a >= 1.0) {
            float n = min(h.a + 1.0, pc.window);
            mean = vec4(h.rg + (c.rg - h.rg) / n, c.b, n);
        }
    }
    imageStore(history_out, p, mean);
    // Halved and unclamped, as the full-directional pass stores it: the
    // denoiser's last pass clamps and applies the final power.
    float vis = mean.g > 0.0 ? 2.0 * mean.r / mean.g : 1.0;
    imageStore(ao_out, p, vec4(0.5 * clamp(vis, 0.0, 2.0), edges, 0.0, 0.0));
}
