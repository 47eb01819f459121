#version 460
// The engine-like producer of AO inputs: world-space meshes to depth and
// normals. Positions and normals are world space, y up.
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(push_constant) uniform Params {
    mat4 projection;
    mat4 view;
} pc;

layout(location = 0) out vec3 view_position;
layout(location = 1) out vec3 world_normal;

void main() {
    vec4 v = pc.view * vec4(in_position, 1.0);
    view_position = v.xyz;
    world_normal = in_normal;
    gl_Position = pc.projection * v;
}
