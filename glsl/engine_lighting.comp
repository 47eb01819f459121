#version 460
// The examples' own lighting pass, standing in for an engine's:
// albedo × (ambient × AO + (1 − ambient) × N·L) from view-space normals and
// vkao's AO, read as SHADER_READ_ONLY_OPTIMAL. Columns left of `split` show
// the AO alone (the viewer's AO-only and split-screen modes). The library
// never dispatches it; the embedding example's engine and the viewer do.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D normals;
layout(set = 0, binding = 1) uniform sampler2D ao;
layout(set = 0, binding = 2, rgba8) uniform writeonly image2D lit;

layout(push_constant) uniform Params {
    vec3 to_light;        // view space
    float split_column;   // left of it unlit by AO (0: AO everywhere)
    vec3 albedo;
    float ambient;        // the ambient share of the light
    vec3 sky;             // where no surface was drawn (zero normal)
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(lit)))) {
        return;
    }
    vec3 n = texelFetch(normals, p, 0).xyz;
    if (dot(n, n) < 1e-6) {
        // No surface: the sky colour, AO or not.
        imageStore(lit, p, vec4(pc.sky, 1.0));
        return;
    }
    float direct = max(dot(normalize(n), normalize(pc.to_light)), 0.0);
    float a = texelFetch(ao, p, 0).r;
    if (float(p.x) < pc.split_column) {
        imageStore(lit, p, vec4(vec3(a), 1.0));
        return;
    }
    float ambient = pc.ambient;
    imageStore(lit, p, vec4(pc.albedo * (ambient * a + (1.0 - ambient) * direct), 1.0));
}
