// View-space reconstruction from a projection's own coefficients; the Rust
// twin is vkao::ao::Camera (view_z, view_from_ndc, project). Valid for any
// projection whose x and y rows do not mix (perspective, orthographic,
// reversed-Z, infinite far, jittered, off-centre).
#ifndef VKAO_CAMERA_GLSL
#define VKAO_CAMERA_GLSL

struct VkaoCamera {
    vec3 px;  // P00, P02, P03
    vec3 py;  // P11, P12, P13
    vec4 pzw; // P22, P23, P32, P33
};

float vkao_view_z(VkaoCamera c, float d) {
    return (c.pzw.w * d - c.pzw.y) / (c.pzw.x - c.pzw.z * d);
}

// Four depths at once (a gather's).
vec4 vkao_view_z(VkaoCamera c, vec4 d) {
    return (c.pzw.w * d - c.pzw.y) / (c.pzw.x - c.pzw.z * d);
}

vec3 vkao_view_from_ndc(VkaoCamera c, vec2 ndc, float z) {
    float w = c.pzw.z * z + c.pzw.w;
    return vec3((ndc.x * w - c.px.y * z - c.px.z) / c.px.x, (ndc.y * w - c.py.y * z - c.py.z) / c.py.x, z);
}

vec2 vkao_project(VkaoCamera c, vec3 v) {
    float w = c.pzw.z * v.z + c.pzw.w;
    return vec2((c.px.x * v.x + c.px.y * v.z + c.px.z) / w, (c.py.x * v.y + c.py.y * v.z + c.py.z) / w);
}

#endif
