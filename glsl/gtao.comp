#version 460
// Ground-truth ambient occlusion (Jimenez et al. 2016, after XeGTAO): per
// slice, march both directions of a screen-space line, keep the highest
// horizon cosine on each side (falling off past the radius towards the
// lowest), clamp the two horizons to the hemisphere around the normal
// projected into the slice, integrate the cosine-weighted visible arc
// analytically, and weight by the projected normal's length. Writes
// (visibility, packed depth edges) for the denoiser. Rust twin: reference::gtao.
#extension GL_EXT_control_flow_attributes : require
#include "common/vkao.glsl"
#include "common/camera.glsl"
#include "common/cacao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int SLICES = 3;
layout(constant_id = 1) const int STEPS = 3;
layout(constant_id = 2) const int NORMAL_MODE = 2;
layout(constant_id = 3) const bool WORLD_NORMALS = false;
layout(constant_id = 4) const bool ORTHOGRAPHIC = false;
layout(constant_id = 5) const bool BLUE_NOISE = false;

layout(set = 0, binding = 0) uniform sampler2D depth_mips; // view distance, 5 levels
layout(set = 0, binding = 1) uniform sampler2D depth_tex;  // hardware depth (normals)
#ifdef NORMALS_FROM_INPUT
layout(set = 0, binding = 2) uniform sampler2D normal_tex;
#endif
#ifdef TEMPORAL
// One slice per frame: (visibility · |n̂|, |n̂|), both in [0, 1], for the
// accumulation pass, before the final power. UNORM8 keeps the transients
// within budget; the running mean averages the rounding out.
layout(set = 0, binding = 3, rg8) uniform writeonly image2D ao_out;
#else
layout(set = 0, binding = 3, rg8) uniform writeonly image2D ao_out;
#endif
layout(set = 0, binding = 4) uniform sampler2D noise_tex;
#ifdef ADAPTIVE
// Adaptive GTAO: slices per pixel from the importance map (4×4 blocks of a
// one-slice base pass), scaled by the load counter like CACAO's budget.
layout(set = 0, binding = 7) uniform sampler2D importance_tex;
layout(set = 0, binding = 8) readonly buffer LoadCounter { uint load_sum; };
#endif
#ifdef BENT_NORMALS
// The visibility-weighted mean unoccluded direction (view space) · 0.5 + 0.5,
// visibility in alpha.
layout(set = 0, binding = 6, rgba8) uniform writeonly image2D bent_out;
#endif

// 128 bytes, the push-constant size every Vulkan device has: hence the
// output size comes from the depth texture, not from here.
layout(push_constant) uniform Params {
    // The projection's own coefficients (vkao::ao::Camera::shader_coefficients):
    // camera_x = P00, P02, P03; camera_y = P11, P12, P13; camera_zw = P22, P23, P32, P33.
    vec3 camera_x;
    float radius;                     // view space: the settings' radius × multiplier
    vec3 camera_y;
    float falloff_range;              // fraction of the radius over which weights fall to 0
    vec4 camera_zw;
    // Rows of the world-to-view normal matrix (read for world-space normals).
    vec3 world_to_view_x;
    float sample_distribution_power;
    vec3 world_to_view_y;
    float thin_occluder_compensation;
    vec3 world_to_view_z;
    float final_value_power;
    float depth_mip_sampling_offset;
    float sky_depth;                  // depth of an empty pixel: 1, or 0 for reversed-Z
    float forward;                    // sign of view-space z in front of the camera
    uint slices_per_cycle;            // temporal mode: slices cycled through; 1 otherwise
    ivec2 noise_offset;               // this frame's blue-noise texel offset
    uint slice_index;                 // temporal mode: this frame's slice of the cycle
    float adaptive_limit;             // adaptive variant: importance threshold
} pc;

VkaoCamera vkao_cam = VkaoCamera(pc.camera_x, pc.camera_y, pc.camera_zw);
ivec2 vkao_size = textureSize(depth_tex, 0);
vec2 vkao_inv_size = 1.0 / vec2(vkao_size);
float vkao_sky_depth = pc.sky_depth;
float vkao_forward = pc.forward;
bool vkao_ortho = ORTHOGRAPHIC;

float vkao_depth_at(ivec2 q) {
    return texelFetch(depth_tex, q, 0).r;
}

#include "common/normals.glsl"

const float PI = 3.14159265359;
// Largest far / near ratio of the two depths around a tap that is still
// interpolated (reference::gtao::INTERPOLATION_SPREAD).
const float GTAO_INTERPOLATION_SPREAD = 1.25;
const float HALF_PI = 1.57079632679;

vec3 position_at(vec2 pixel_centre, float dist) {
    return vkao_view_from_ndc(vkao_cam, pixel_centre * vkao_inv_size * 2.0 - 1.0, vkao_forward * dist);
}

// position_at for the taps, with the two divisions turned into products by
// reciprocals computed once per pixel (llvmpipe keeps IEEE divisions).
vec3 tap_position(vec2 pixel_centre, float dist, vec2 inv_p) {
    float z = vkao_forward * dist;
    vec2 ndc = pixel_centre * vkao_inv_size * 2.0 - 1.0;
    float w = pc.camera_zw.z * z + pc.camera_zw.w;
    return vec3((ndc.x * w - pc.camera_x.y * z - pc.camera_x.z) * inv_p.x, (ndc.y * w - pc.camera_y.y * z - pc.camera_y.z) * inv_p.y, z);
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, vkao_size))) {
        return;
    }
    // The centre and its four neighbours from two gathers of level 0 at the
    // centre's top-left and bottom-right corners (the sampler clamps to the
    // edge, as clamped fetches would). Gather order: (i0, j1), (i1, j1),
    // (i1, j0), (i0, j0).
    vec4 tl = textureGather(depth_mips, vec2(p) * vkao_inv_size, 0);     // (-1,0) (0,0) (0,-1) (-1,-1)
    vec4 br = textureGather(depth_mips, vec2(p + 1) * vkao_inv_size, 0); // (0,1) (1,1) (1,0) (0,0)
    float dist = tl.y;
    float zl = tl.x;
    float zr = br.z;
    float zt = tl.z;
    float zb = br.x;
    if (isinf(dist)) {
#ifdef TEMPORAL
        imageStore(ao_out, p, vec4(1.0, 1.0, 0.0, 0.0));
#else
        imageStore(ao_out, p, vec4(0.5, cacao_pack_edges(vec4(0.0)), 0.0, 0.0)); // visibility 1, halved
#endif
        return;
    }
    float edges = cacao_pack_edges(cacao_edges(dist, zl, zr, zt, zb));
    vec3 c = position_at(vec2(p) + 0.5, dist);
    vec3 v = ORTHOGRAPHIC ? vec3(0.0, 0.0, -vkao_forward) : -normalize(c);
#ifdef NORMALS_FROM_INPUT
    vec3 n = vkao_decode_normal(NORMAL_MODE, vkao_engine_normal_texel(p));
    if (WORLD_NORMALS) {
        n = normalize(vec3(dot(pc.world_to_view_x, n), dot(pc.world_to_view_y, n), dot(pc.world_to_view_z, n)));
    }
#else
    vec3 n = vkao_reconstruct_normal(NORMAL_MODE, p, vkao_position_at(p));
#endif

    float radius = pc.radius;
    float falloff_range = pc.falloff_range * radius;
    float falloff_from = radius - falloff_range;
    float falloff_mul = -1.0 / falloff_range;
    float falloff_add = falloff_from / falloff_range + 1.0;

    // Radius in pixels at this depth.
    float w = pc.camera_zw.z * c.z + pc.camera_zw.w;
    float r_px = radius * abs(pc.camera_x.x) / abs(w) * 0.5 / vkao_inv_size.x;
    if (r_px < 1.3) {
#ifdef TEMPORAL
        imageStore(ao_out, p, vec4(1.0, 1.0, 0.0, 0.0));
#else
        imageStore(ao_out, p, vec4(0.5, edges, 0.0, 0.0)); // visibility 1, halved
#endif
        return;
    }
    float min_s = 1.3 / r_px;

    vec2 noise;
    if (BLUE_NOISE) {
        noise = texelFetch(noise_tex, (p + pc.noise_offset) % textureSize(noise_tex, 0), 0).rg;
    } else {
        noise = vec2(vkao_ign(vec2(p)), vkao_ign(vec2(p) + vec2(5.588238)));
    }

    float visibility = 0.0;
    float weight_sum = 0.0;
    vec2 inv_p = vec2(1.0 / pc.camera_x.x, 1.0 / pc.camera_y.x);
    // Two unit vectors perpendicular to v, from which each slice's direction
    // is turned (v is never along view x inside a frustum narrower than 180°).
    vec3 slice_x = normalize(vec3(1.0, 0.0, 0.0) - v * v.x);
    vec3 slice_y = cross(v, slice_x);
    vec2 size_f = vec2(vkao_size);
    vec2 centre = vec2(p) + 0.5;
    int top_mip = textureQueryLevels(depth_mips) - 1;
    // A step's MIP level is clamp(int(log2(max(|offset|, 1)) − offset_bias),
    // 0, top_mip): level k from |offset| ≥ 2^(k + bias) on. Comparing the
    // squared offset against these squared thresholds takes the length
    // and log2 out of every step; levels past the pyramid never match.
    // vkao::ao::GTAO_MIPS − 1 (a compile-time assertion there keeps them in step).
    const int MAX_LEVELS = 4;
    float level_from_sq[MAX_LEVELS];
    [[unroll]] for (int k = 1; k <= MAX_LEVELS; ++k) {
        level_from_sq[k - 1] = k <= top_mip ? exp2(2.0 * (float(k) + pc.depth_mip_sampling_offset)) : VKAO_SKY;
    }
    // The step distances do not depend on the slice.
    float step_s[STEPS];
    [[unroll]] for (int step = 0; step < STEPS; ++step) {
        step_s[step] = pow((float(step) + noise.y) / float(STEPS), pc.sample_distribution_power) + min_s;
    }
#ifdef ADAPTIVE
    ivec2 isize = textureSize(importance_tex, 0);
    float average = float(load_sum) / (255.0 * float(isize.x * isize.y));
    float effective = clamp(texelFetch(importance_tex, p >> 2, 0).r * min(1.0, pc.adaptive_limit / max(average, 1e-4)), 0.0, 1.0);
    int slice_count = 1 + int(round(effective * float(SLICES - 1)));
    // Slice k's angle is (k + noise.x) / slice_count · π: the first slice's
    // direction turned k times by π / slice_count.
    vec2 slice_dir = vec2(cos(noise.x / float(slice_count) * PI), sin(noise.x / float(slice_count) * PI));
    vec2 slice_turn = vec2(cos(PI / float(slice_count)), sin(PI / float(slice_count)));
    for (int slice = 0; slice < slice_count; ++slice) {
#else
    int slice_count = SLICES;
#ifdef BENT_NORMALS
    vec3 bent = vec3(0.0);
#endif
    // Slice k's angle is (k + noise.x + frame slice) / (SLICES · cycle) · π
    // (temporal mode walks the full-directional slice set one per frame):
    // the first slice's direction turned k times by π / (SLICES · cycle),
    // so two cos/sin pairs per pixel serve every slice.
    float slice_step = PI / (float(SLICES) * float(pc.slices_per_cycle));
    float first_angle = (noise.x + float(pc.slice_index)) * slice_step;
    vec2 slice_dir = vec2(cos(first_angle), sin(first_angle));
    vec2 slice_turn = vec2(cos(slice_step), sin(slice_step));
    [[unroll]] for (int slice = 0; slice < SLICES; ++slice) {
#endif
        // The paper's slices are uniform in angle around the view vector,
        // not on screen: away from the image centre, equal screen angles
        // bunch the slices around v, which biased an open plane dark where
        // it faces the camera and light at grazing angles. So the slice
        // angle picks a direction perpendicular to v, and the march follows
        // that direction's image on screen.
        vec3 slice_3d = slice_x * slice_dir.x - slice_y * slice_dir.y;
        vec3 towards = ORTHOGRAPHIC ? slice_3d : slice_3d - c * (slice_3d.z / c.z);
        vec2 omega = normalize(vec2(towards.x * sign(pc.camera_x.x), towards.y * sign(pc.camera_y.x)));
        // The march's major screen axis, and the slice's slope against it.
        bool x_major = abs(omega.x) >= abs(omega.y);
        float slope = x_major ? omega.y / omega.x : omega.x / omega.y;
        slice_dir = vkao_rotate(slice_dir, slice_turn);
        // slice_3d is the slice's direction perpendicular to v (the march's
        // image on screen projected back off v), and both are unit and
        // perpendicular, so the slice plane's normal needs no normalising.
        vec3 axis = cross(slice_3d, v);
        vec3 proj_n = n - axis * dot(n, axis);
        float proj_len = length(proj_n);
        if (proj_len < 1e-4) {
            continue;
        }
        float sign_n = sign(dot(slice_3d, proj_n));
        float cos_n = clamp(dot(proj_n, v) / proj_len, -1.0, 1.0);
        float n_angle = sign_n * acos(cos_n);
        // sin(±acos(c)) = ±sqrt(1 − c²).
        float sin_n = sign_n * sqrt(max(1.0 - cos_n * cos_n, 0.0));
        // cos(n ± π/2) = ∓sin(n)
        float low0 = -sin_n;
        float low1 = sin_n;
        float hc0 = low0;
        float hc1 = low1;
        [[unroll]] for (int step = 0; step < STEPS; ++step) {
            // Not rounded to whole pixels: a rounded offset leaves the slice,
            // and on a plane seen at an angle a tap beside the slice can lie
            // above its horizon (an open plane came out 1-2% dark).
            vec2 offset = step_s[step] * omega * r_px;
            float len_sq = max(dot(offset, offset), 1.0);
            int mip = 0;
            [[unroll]] for (int k = 0; k < MAX_LEVELS; ++k) {
                mip += len_sq >= level_from_sq[k] ? 1 : 0;
            }
            ivec2 mip_lim = max((vkao_size >> mip) - 1, ivec2(0));
            for (int side = 0; side < 2; ++side) {
                // The tap point itself, in pixel-centre coordinates; off
                // screen there is nothing to see.
                vec2 sp = centre + (side == 0 ? offset : -offset);
                if (any(lessThan(sp, vec2(0.0))) || any(greaterThanEqual(sp, size_f))) {
                    continue;
                }
                vec2 at = sp;
                float sz;
                if (step == 0) {
                    // The nearest tap, a pixel or two out, where half a
                    // pixel of depth mismatch tilts its horizon most: at
                    // the centre of the pixel column (row, for a mostly
                    // vertical slice) the point is in, exactly on the slice,
                    // with the depth interpolated between the two pixels of
                    // that column around it (on a plane's surface). Across a
                    // depth edge (a spread of more than 25%) it would float
                    // between the two surfaces, so there the nearer pixel's
                    // own point is used. Farther taps read the texel under
                    // the point: a second fetch each cost a third more time.
                    float major = floor(x_major ? sp.x : sp.y) + 0.5;
                    float minor = (x_major ? centre.y : centre.x) + (major - (x_major ? centre.x : centre.y)) * slope;
                    float first = floor(minor - 0.5);
                    float t = minor - 0.5 - first;
                    ivec2 q0 = ivec2(x_major ? vec2(major, first) : vec2(first, major));
                    ivec2 q1 = q0 + (x_major ? ivec2(0, 1) : ivec2(1, 0));
                    float z0 = texelFetch(depth_mips, clamp(q0 >> mip, ivec2(0), mip_lim), mip).r;
                    float z1 = texelFetch(depth_mips, clamp(q1 >> mip, ivec2(0), mip_lim), mip).r;
                    if (!isinf(max(z0, z1)) && max(z0, z1) <= min(z0, z1) * GTAO_INTERPOLATION_SPREAD) {
                        sz = mix(z0, z1, t);
                        at = x_major ? vec2(major, minor) : vec2(minor, major);
                    } else {
                        sz = t < 0.5 ? z0 : z1;
                        at = vec2(t < 0.5 ? q0 : q1) + 0.5;
                    }
                } else {
                    sz = texelFetch(depth_mips, min(ivec2(sp) >> mip, mip_lim), mip).r;
                }
                if (isinf(sz)) {
                    continue;
                }
                vec3 delta = tap_position(at, sz, inv_p) - c;
                float fall_len = length(vec3(delta.xy, delta.z * (1.0 + pc.thin_occluder_compensation)));
                float hor = dot(delta, v) * inversesqrt(dot(delta, delta));
                float wgt = clamp(fall_len * falloff_mul + falloff_add, 0.0, 1.0);
                if (side == 0) {
                    hc0 = max(hc0, mix(low0, hor, wgt));
                } else {
                    hc1 = max(hc1, mix(low1, hor, wgt));
                }
            }
        }
        float x0 = clamp(hc1, -1.0, 1.0);
        float x1 = clamp(hc0, -1.0, 1.0);
        float h0 = -acos(x0);
        float h1 = acos(x1);
        // cos(2h − n) from cos h and sin h (h0 = −acos(x0): cos x0, sin
        // −sqrt(1 − x0²)); where the clamp to n ± π/2 below bites,
        // cos(2h − n) = cos(n ± π) = −cos n.
        float s0 = -sqrt(max(1.0 - x0 * x0, 0.0));
        float s1 = sqrt(max(1.0 - x1 * x1, 0.0));
        float cos_2h0_n = abs(h0 - n_angle) > HALF_PI ? -cos_n : (2.0 * x0 * x0 - 1.0) * cos_n + 2.0 * x0 * s0 * sin_n;
        float cos_2h1_n = abs(h1 - n_angle) > HALF_PI ? -cos_n : (2.0 * x1 * x1 - 1.0) * cos_n + 2.0 * x1 * s1 * sin_n;
        h0 = n_angle + clamp(h0 - n_angle, -HALF_PI, HALF_PI);
        h1 = n_angle + clamp(h1 - n_angle, -HALF_PI, HALF_PI);
        float arc0 = (cos_n + 2.0 * h0 * sin_n - cos_2h0_n) * 0.25;
        float arc1 = (cos_n + 2.0 * h1 * sin_n - cos_2h1_n) * 0.25;
        visibility += proj_len * (arc0 + arc1);
        weight_sum += proj_len;
#ifdef BENT_NORMALS
        // XeGTAO's bent normal of the slice: the arc's mean direction in the
        // slice frame (x along the slice, z towards the viewer), turned so
        // that frame's -z axis becomes the view vector.
        float t0 = (6.0 * sin(h0 - n_angle) - sin(3.0 * h0 - n_angle) + 6.0 * sin(h1 - n_angle) - sin(3.0 * h1 - n_angle) + 16.0 * sin(n_angle) - 3.0 * (sin(h0 + n_angle) + sin(h1 + n_angle))) / 12.0;
        float t1 = (-cos(3.0 * h0 - n_angle) - cos(3.0 * h1 - n_angle) + 8.0 * cos(n_angle) - 3.0 * (cos(h0 + n_angle) + cos(h1 + n_angle))) / 12.0;
        bent += (slice_3d * t0 + v * t1) * proj_len;
#endif
    }
    // The paper's estimator: the mean over slices of |n̂|·(arc0 + arc1),
    // not divided by Σ|n̂| (that lightens every surface not facing the
    // camera). One slice's estimate may exceed 1, so it is stored halved
    // and unclamped up to 2: the denoiser averages such estimates, and its
    // last pass clamps and applies the final power to the mean.
#ifdef TEMPORAL
    // This frame's one slice, as (estimate / 2, 1): UNORM holds 1 exactly
    // (one half it does not), so twice the accumulation's ratio of means
    // is the mean estimate with no bias. A slice the normal is
    // perpendicular to contributes 0, as it does to the full mean.
    imageStore(ao_out, p, vec4(0.5 * visibility / float(slice_count), 1.0, 0.0, 0.0));
#else
    visibility = weight_sum > 0.0 ? visibility / float(slice_count) : 1.0;
    imageStore(ao_out, p, vec4(0.5 * visibility, edges, 0.0, 0.0));
#ifdef BENT_NORMALS
    vec3 bn = length(bent) > 1e-6 ? normalize(bent) : n;
    float shown = max(pow(clamp(visibility, 0.0, 1.0), pc.final_value_power), 0.03);
    imageStore(bent_out, p, vec4(bn * 0.5 + 0.5, shown));
#endif
#endif
}
