// View-space normals: decoded from an engine's normal buffer, or rebuilt
// from depth at three qualities. Rust twin: vkao::reference::normals.
// Before including, define vkao_depth_at(ivec2) returning hardware depth and
// declare `VkaoCamera vkao_cam`, `vec2 vkao_inv_size`, `ivec2 vkao_size`,
// `float vkao_sky_depth`, `float vkao_forward`, `bool vkao_ortho`.
#ifndef VKAO_NORMALS_GLSL
#define VKAO_NORMALS_GLSL

bool vkao_is_sky(float d) {
    return vkao_depth_is_sky(d, vkao_sky_depth);
}

// View-space position of pixel q (clamped to the image); w = 0 marks sky.
vec4 vkao_position_at(ivec2 q) {
    q = clamp(q, ivec2(0), vkao_size - 1);
    float d = vkao_depth_at(q);
    if (vkao_is_sky(d)) {
        return vec4(0.0);
    }
    float z = vkao_view_z(vkao_cam, d);
    return vec4(vkao_view_from_ndc(vkao_cam, vkao_pixel_ndc(q, vkao_inv_size), z), 1.0);
}

vec3 vkao_to_eye(vec3 v) {
    return vkao_ortho ? vec3(0.0, 0.0, -vkao_forward) : -normalize(v);
}

vec3 vkao_face_viewer(vec3 n, vec3 v) {
    return dot(n, vkao_to_eye(v)) < 0.0 ? -n : n;
}

// The difference vector along one axis (dir = (1,0) or (0,1)) from centre
// c, taken on the side `positive` (c→next) or the other (prev→c).
vec3 vkao_axis_delta(vec4 c, vec4 prev, vec4 next, bool positive) {
    return positive ? next.xyz - c.xyz : c.xyz - prev.xyz;
}

// Which side to differentiate on: `quality` 0 follows the 2×2 quad like
// hardware derivatives, 1 takes the neighbour nearer in depth, 2 takes the
// side whose depth extrapolates best (|2·d1 − d2 − d0| smallest).
bool vkao_pick_positive(int quality, ivec2 p, ivec2 dir, vec4 c, vec4 prev, vec4 next) {
    bool has_prev = prev.w > 0.0 && all(greaterThanEqual(p - dir, ivec2(0)));
    bool has_next = next.w > 0.0 && all(lessThan(p + dir, vkao_size));
    if (!has_prev || !has_next) {
        return has_next;
    }
    if (quality == 0) {
        return ((dir.x != 0 ? p.x : p.y) & 1) == 0;
    }
    if (quality == 1) {
        return abs(next.z - c.z) <= abs(prev.z - c.z);
    }
    vec4 prev2 = vkao_position_at(p - 2 * dir);
    vec4 next2 = vkao_position_at(p + 2 * dir);
    float e_prev = prev2.w > 0.0 ? abs(2.0 * prev.z - prev2.z - c.z) : 1e30;
    float e_next = next2.w > 0.0 ? abs(2.0 * next.z - next2.z - c.z) : 1e30;
    return e_next <= e_prev;
}

vec3 vkao_reconstruct_normal(int quality, ivec2 p, vec4 c) {
    vec4 l = vkao_position_at(p - ivec2(1, 0));
    vec4 r = vkao_position_at(p + ivec2(1, 0));
    vec4 u = vkao_position_at(p - ivec2(0, 1));
    vec4 d = vkao_position_at(p + ivec2(0, 1));
    bool ok_h = (l.w > 0.0 && p.x > 0) || (r.w > 0.0 && p.x + 1 < vkao_size.x);
    bool ok_v = (u.w > 0.0 && p.y > 0) || (d.w > 0.0 && p.y + 1 < vkao_size.y);
    if (!ok_h || !ok_v) {
        return vkao_to_eye(c.xyz);
    }
    vec3 h = vkao_axis_delta(c, l, r, vkao_pick_positive(quality, p, ivec2(1, 0), c, l, r));
    vec3 v = vkao_axis_delta(c, u, d, vkao_pick_positive(quality, p, ivec2(0, 1), c, u, d));
    vec3 n = cross(h, v);
    float len = length(n);
    return len > 0.0 ? vkao_face_viewer(n / len, c.xyz) : vkao_to_eye(c.xyz);
}

#ifdef NORMALS_FROM_INPUT
// The engine normal texel of pixel p. The buffer is the depth's size, or,
// in the half-resolution evaluation, the full-resolution buffer (twice the
// depth's size, rounded up), read at the top-left texel of p's 2×2 block:
// the texel the half-resolution depth took. Before including, declare
// `sampler2D normal_tex`.
vec4 vkao_engine_normal_texel(ivec2 p) {
    ivec2 size = textureSize(normal_tex, 0);
    ivec2 stride = (size + 1) / vkao_size;
    return texelFetch(normal_tex, min(p * stride, size - 1), 0);
}
#endif

// Engine normal encodings (spec constant NORMAL_ENCODING).
const int VKAO_NORMALS_RAW = 0;      // RGBA16F: xyz as is
const int VKAO_NORMALS_UNORM = 1;    // RGB10A2 / RGBA8: xyz * 2 - 1
const int VKAO_NORMALS_OCT_SNORM = 2; // RG16 snorm octahedral
const int VKAO_NORMALS_OCT_UNORM = 3; // RG16 unorm octahedral ([0,1] mapped)

vec3 vkao_oct_decode(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) {
        n.xy = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    }
    return n;
}

vec3 vkao_decode_normal(int encoding, vec4 t) {
    vec3 n;
    if (encoding == VKAO_NORMALS_RAW) {
        n = t.xyz;
    } else if (encoding == VKAO_NORMALS_UNORM) {
        n = t.xyz * 2.0 - 1.0;
    } else if (encoding == VKAO_NORMALS_OCT_SNORM) {
        n = vkao_oct_decode(t.xy);
    } else {
        n = vkao_oct_decode(t.xy * 2.0 - 1.0);
    }
    float len = length(n);
    return len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);
}

#endif
