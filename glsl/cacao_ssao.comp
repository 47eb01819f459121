#version 460
// CACAO's SSAO on one de-interleaved layer: symmetric tap pairs inside the
// projected radius, obscurance max(0, n·d/|d| − h) · max(0, 1 − |d|²/R²),
// a detail term from the four layer neighbours, distance fade, shadow
// multiplier, power and clamp. Writes (occlusion, packed depth edges).
// The taps sample a disc whose extent is that of the table's first
// DISC_PAIRS taps, however many there are: N taps are the table's first N
// scaled by sqrt(DISC_PAIRS / N), so more taps sample the same disc more
// densely and every count estimates the same value. With ADAPTIVE it adds
// taps (up to 32 pairs) where the importance map says the AO varies, scaled
// by the frame's load counter, and blends with the base result.
// Rust twin: reference::cacao.
#extension GL_EXT_control_flow_attributes : require
#include "common/vkao.glsl"
#include "common/camera.glsl"
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int TAP_PAIRS = 5;
layout(constant_id = 1) const int NORMAL_MODE = 2;
layout(constant_id = 2) const int MIPS = 1;
layout(constant_id = 3) const int LAYER_STEP = 1;
layout(constant_id = 4) const bool WORLD_NORMALS = false;
layout(constant_id = 5) const bool ORTHOGRAPHIC = false;
// 1: AO at full resolution; 2: at half resolution (the layers sample every
// other pixel and apply's result is upsampled).
layout(constant_id = 6) const int STRIDE = 1;
// The disc the taps sample, as the table taps that reach its edge.
layout(constant_id = 7) const int DISC_PAIRS = 5;

layout(set = 0, binding = 0) uniform sampler2DArray layers;   // view distance, R16F, MIPS levels
layout(set = 0, binding = 1) uniform sampler2D depth_tex;     // full-resolution hardware depth
#ifdef NORMALS_FROM_INPUT
layout(set = 0, binding = 2) uniform sampler2D normal_tex;
#endif
layout(set = 0, binding = 3, rg8) uniform writeonly image2DArray ao_out;
#ifdef ADAPTIVE
layout(set = 0, binding = 4) uniform sampler2D importance_tex;
layout(set = 0, binding = 5) readonly buffer LoadCounter { uint load_sum; };
layout(set = 0, binding = 6) uniform sampler2DArray base_ao;
#ifdef DEBUG_TAPS
layout(set = 0, binding = 7, r8) uniform writeonly image2DArray taps_out;
#endif
#endif

layout(push_constant) uniform Params {
    // The projection's own coefficients (vkao::ao::Camera::shader_coefficients):
    // camera_x = P00, P02, P03; camera_y = P11, P12, P13; camera_zw = P22, P23, P32, P33.
    vec3 camera_x;
    float inv_full_width;            // of the full-resolution output
    vec3 camera_y;
    float inv_full_height;
    vec4 camera_zw;
    // Rows of the world-to-view normal matrix (read for world-space normals).
    vec3 world_to_view_x;
    float radius;
    vec3 world_to_view_y;
    float horizon_angle_threshold;
    vec3 world_to_view_z;
    float shadow_multiplier;
    float shadow_power;
    float shadow_clamp;
    float fade_out_from;
    float fade_out_to;
    float detail_shadow_strength;
    float sky_depth;                 // depth of an empty pixel: 1, or 0 for reversed-Z
    float forward;                   // sign of view-space z in front of the camera
    float adaptive_limit;            // adaptive pass: importance threshold
} pc;

VkaoCamera vkao_cam = VkaoCamera(pc.camera_x, pc.camera_y, pc.camera_zw);
vec2 vkao_inv_size = vec2(pc.inv_full_width, pc.inv_full_height);
ivec2 vkao_size = textureSize(depth_tex, 0);
float vkao_sky_depth = pc.sky_depth;
float vkao_forward = pc.forward;
bool vkao_ortho = ORTHOGRAPHIC;

float vkao_depth_at(ivec2 q) {
    return texelFetch(depth_tex, q, 0).r;
}

#include "common/normals.glsl"

vec3 position_at(vec2 full_px, float dist) {
    return vkao_view_from_ndc(vkao_cam, full_px * vkao_inv_size * 2.0 - 1.0, vkao_forward * dist);
}

float obscurance(vec3 c, vec3 n, vec3 s, float radius, float h) {
    vec3 d = s - c;
    float len2 = dot(d, d);
    if (len2 < 1e-12) {
        return 0.0;
    }
    return max(0.0, dot(n, d) * inversesqrt(len2) - h) * max(0.0, 1.0 - len2 / (radius * radius));
}

// One tap pair's obscurance sum and count. `reach` is |off|, which the
// callers know from the table, so the MIP level is three comparisons: level
// k is taken from a reach of 2^(k+2) texels on, i.e.
// clamp(floor(log2(max(reach, 1))) − 2, 0, MIPS − 1) without the log2.
vec2 tap_pair(vec2 off, float reach, ivec2 q, int layer, vec3 c, vec3 n, float radius, float h) {
    ivec2 lsize = textureSize(layers, 0).xy;
    int mip = 0;
    [[unroll]] for (int k = 1; k < MIPS; ++k) {
        mip += reach >= float(4 << k) ? 1 : 0;
    }
    vec2 sum = vec2(0.0);
    [[unroll]] for (int side = 0; side < 2; ++side) {
        vec2 t = vec2(q) + (side == 0 ? off : -off);
        ivec2 tq = clamp(ivec2(floor(t + 0.5)), ivec2(0), lsize - 1);
        ivec2 mq = min(tq >> mip, max((lsize >> mip) - 1, ivec2(0)));
        float z = texelFetch(layers, ivec3(mq, layer), mip).r;
        sum.y += 1.0;
        if (!isinf(z)) {
            vec2 full = vec2((tq * 2 + cacao_layer_offset(layer)) * STRIDE) + 0.5;
            sum.x += obscurance(c, n, position_at(full, z), radius, h);
        }
    }
    return sum;
}

// The base pass: TAP_PAIRS is a constant, so the loop unrolls and the tap
// table is read with constant indices.
vec2 base_taps(ivec2 q, int layer, vec3 c, vec3 n, float r_layer, float radius, float h) {
    vec2 sum = vec2(0.0);
    [[unroll]] for (int i = 0; i < TAP_PAIRS; ++i) {
        sum += tap_pair(cacao_tap(i, layer) * r_layer, length(CACAO_TAPS[i]) * r_layer, q, layer, c, n, radius, h);
    }
    return sum;
}

// The adaptive extra taps: a per-pixel count, so a rolled loop that stops
// when the whole SIMD group is done; the direction is computed from the
// table's own formula instead of indexing the table dynamically.
vec2 extra_taps(int end, ivec2 q, int layer, vec3 c, vec3 n, float r_layer, float radius, float h) {
    vec2 sum = vec2(0.0);
    for (int i = TAP_PAIRS; i < end; ++i) {
        float r = sqrt((float(i) + 0.5) / 32.0);
        float a = float(i) * 2.39996323 + 0.3;
        vec2 t = r * vec2(cos(a), sin(a));
        int rot = layer & 3;
        t = rot == 0 ? t : rot == 1 ? vec2(-t.y, t.x) : rot == 2 ? -t : vec2(t.y, -t.x);
        sum += tap_pair(t * r_layer, r * r_layer, q, layer, c, n, radius, h);
    }
    return sum;
}

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    int layer = int(gl_GlobalInvocationID.z) * LAYER_STEP;
    ivec2 lsize = textureSize(layers, 0).xy;
    if (any(greaterThanEqual(q, lsize))) {
        return;
    }
    float radius = pc.radius;
    float h = pc.horizon_angle_threshold;
    // The centre and its four layer neighbours from two gathers of level 0
    // at the centre's top-left and bottom-right corners (the sampler clamps
    // to the edge, as clamped fetches would). Gather order: (i0, j1),
    // (i1, j1), (i1, j0), (i0, j0).
    vec2 inv_lsize = 1.0 / vec2(lsize);
    vec4 tl = textureGather(layers, vec3(vec2(q) * inv_lsize, float(layer)), 0);     // (-1,0) (0,0) (0,-1) (-1,-1)
    vec4 br = textureGather(layers, vec3(vec2(q + 1) * inv_lsize, float(layer)), 0); // (0,1) (1,1) (1,0) (0,0)
    float dist = tl.y;
    ivec2 ao_size = (vkao_size + STRIDE - 1) / STRIDE;
    ivec2 p_ao = cacao_full_pixel(q, layer, ao_size);
    ivec2 p = min(p_ao * STRIDE, vkao_size - 1);
    if (isinf(dist)) {
        imageStore(ao_out, ivec3(q, layer), vec4(0.0, cacao_pack_edges(vec4(0.0)), 0.0, 0.0));
#ifdef DEBUG_TAPS
        imageStore(taps_out, ivec3(q, layer), vec4(0.0));
#endif
        return;
    }
    vec3 c = position_at(vec2(p) + 0.5, dist);
#ifdef NORMALS_FROM_INPUT
    vec3 n = vkao_decode_normal(NORMAL_MODE, texelFetch(normal_tex, p, 0));
    if (WORLD_NORMALS) {
        n = normalize(vec3(dot(pc.world_to_view_x, n), dot(pc.world_to_view_y, n), dot(pc.world_to_view_z, n)));
    }
#else
    vec3 n = vkao_reconstruct_normal(NORMAL_MODE, p, vkao_position_at(p));
#endif

    // Edges against the layer's own neighbours (two full-resolution pixels away).
    float zl = tl.x;
    float zr = br.z;
    float zt = tl.z;
    float zb = br.x;
    vec4 edges = cacao_edges(dist, zl, zr, zt, zb);

    // Projected radius in layer texels.
    float w = pc.camera_zw.z * c.z + pc.camera_zw.w;
    float r_layer = radius * abs(pc.camera_x.x) / abs(w) * 0.5 / vkao_inv_size.x * 0.5 / float(STRIDE);

    float detail = pc.detail_shadow_strength;
    vec4 zn = vec4(zl, zr, zt, zb);
    float detail_sum = 0.0;
    for (int i = 0; i < 4; ++i) {
        ivec2 o = i == 0 ? ivec2(-1, 0) : i == 1 ? ivec2(1, 0) : i == 2 ? ivec2(0, -1) : ivec2(0, 1);
        if (!isinf(zn[i])) {
            ivec2 nq = clamp(q + o, ivec2(0), lsize - 1);
            detail_sum += obscurance(c, n, position_at(vec2((nq * 2 + cacao_layer_offset(layer)) * STRIDE) + 0.5, zn[i]), radius, h);
        }
    }

    float fade = clamp((dist - pc.fade_out_from) / max(pc.fade_out_to - pc.fade_out_from, 1e-6), 0.0, 1.0);
    int extra = 0;
#ifdef ADAPTIVE
    // Importance of this pixel's 8×8 block, scaled down when the whole frame
    // is important (the load counter) so the extra work stays bounded.
    ivec2 block = p_ao >> 3;
    float importance = texelFetch(importance_tex, block, 0).r;
    ivec2 isize = textureSize(importance_tex, 0);
    float average = float(load_sum) / (255.0 * float(isize.x * isize.y));
    float scale = min(1.0, pc.adaptive_limit / max(average, 1e-4));
    float effective = clamp(importance * scale, 0.0, 1.0);
    extra = int(round(effective * float(32 - TAP_PAIRS)));
#endif
    // All the pixel's taps over the same disc: the count only changes how
    // densely it is sampled.
    float r_taps = r_layer * sqrt(float(DISC_PAIRS) / float(TAP_PAIRS + extra));
    vec2 sum = base_taps(q, layer, c, n, r_taps, radius, h);
    if (extra > 0) {
        sum += extra_taps(TAP_PAIRS + extra, q, layer, c, n, r_taps, radius, h);
    }
    float obs = (sum.x + detail * detail_sum) / (sum.y + detail * 4.0) * (1.0 - fade);
    float occ = min(pow(clamp(obs * pc.shadow_multiplier, 0.0, 1.0), pc.shadow_power), pc.shadow_clamp);
#ifdef ADAPTIVE
    if (extra > 0) {
        float base = texelFetch(base_ao, ivec3(q, layer), 0).r;
        occ = mix(base, occ, effective);
    }
#ifdef DEBUG_TAPS
    imageStore(taps_out, ivec3(q, layer), vec4(float(TAP_PAIRS + extra) / 32.0));
#endif
#endif
    imageStore(ao_out, ivec3(q, layer), vec4(occ, cacao_pack_edges(edges), 0.0, 0.0));
}
