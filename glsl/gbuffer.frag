#version 460
// Writes the normal the way an engine's G-buffer would: view or world space,
// in the encoding of the target format, turned towards the camera so mesh
// winding does not matter.
layout(constant_id = 0) const int ENCODING = 0; // 0 raw, 1 unorm, 2 octahedral snorm, 3 octahedral unorm
layout(constant_id = 1) const bool WORLD_SPACE = false;
layout(constant_id = 2) const bool ORTHOGRAPHIC = false;
layout(constant_id = 3) const float FORWARD = -1.0;

layout(push_constant) uniform Params {
    mat4 projection;
    mat4 view;
} pc;

layout(location = 0) in vec3 view_position;
layout(location = 1) in vec3 world_normal;
layout(location = 0) out vec4 out_normal;

vec2 oct_encode(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    if (n.z < 0.0) {
        n.xy = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    }
    return n.xy;
}

void main() {
    vec3 wn = normalize(world_normal);
    vec3 vn = normalize(mat3(pc.view) * wn);
    vec3 to_eye = ORTHOGRAPHIC ? vec3(0.0, 0.0, -FORWARD) : -normalize(view_position);
    if (dot(vn, to_eye) < 0.0) {
        vn = -vn;
        wn = -wn;
    }
    vec3 n = WORLD_SPACE ? wn : vn;
    if (ENCODING == 0) {
        out_normal = vec4(n, 0.0);
    } else if (ENCODING == 1) {
        out_normal = vec4(n * 0.5 + 0.5, 1.0);
    } else if (ENCODING == 2) {
        out_normal = vec4(oct_encode(n), 0.0, 1.0);
    } else {
        out_normal = vec4(oct_encode(n) * 0.5 + 0.5, 0.0, 1.0);
    }
}
