#version 460
// The embedding example's own lighting pass, standing in for an engine's:
// albedo × (ambient × AO + (1 − ambient) × N·L) from view-space normals and
// vkao's AO, read as SHADER_READ_ONLY_OPTIMAL. vkao never dispatches it; the
// example's engine does, with its own pipeline and command buffers.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D normals;
layout(set = 0, binding = 1) uniform sampler2D ao;
layout(set = 0, binding = 2, rgba8) uniform writeonly image2D lit;

layout(push_constant) uniform Params {
    vec4 to_light; // view space, w unused
    vec4 albedo_ambient; // rgb albedo, a the ambient share
    vec4 sky; // rgb, where no surface was drawn (zero normal)
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(lit)))) {
        return;
    }
    vec3 n = texelFetch(normals, p, 0).xyz;
    if (dot(n, n) < 1e-6) {
        imageStore(lit, p, vec4(pc.sky.rgb, 1.0));
        return;
    }
    float direct = max(dot(normalize(n), normalize(pc.to_light.xyz)), 0.0);
    float a = texelFetch(ao, p, 0).r;
    float ambient = pc.albedo_ambient.a;
    imageStore(lit, p, vec4(pc.albedo_ambient.rgb * (ambient * a + (1.0 - ambient) * direct), 1.0));
}
