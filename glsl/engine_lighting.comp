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
    vec4 to_light; // view space; w: the split column (0: lit everywhere)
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
        // No surface: the sky colour, AO or not.
        imageStore(lit, p, vec4(pc.sky.rgb, 1.0));
        return;
    }
    float direct = max(dot(normalize(n), normalize(pc.to_light.xyz)), 0.0);
    float a = texelFetch(ao, p, 0).r;
    if (float(p.x) < pc.to_light.w) {
        imageStore(lit, p, vec4(vec3(a), 1.0));
        return;
    }
    float ambient = pc.albedo_ambient.a;
    imageStore(lit, p, vec4(pc.albedo_ambient.rgb * (ambient * a + (1.0 - ambient) * direct), 1.0));
}
