#version 460
// Importance map: max − min of the base occlusion over each 8×8 block of
// full-resolution pixels (4×4 texels of every computed layer).
layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 0) const int LAYER_STEP = 1;

layout(set = 0, binding = 0) uniform sampler2DArray ao;
layout(set = 0, binding = 1, r8) uniform writeonly image2D importance_out;

void main() {
    ivec2 b = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(b, imageSize(importance_out)))) {
        return;
    }
    ivec2 lsize = textureSize(ao, 0).xy;
    float lo = 1.0;
    float hi = 0.0;
    for (int layer = 0; layer < 4; layer += LAYER_STEP) {
        for (int i = 0; i < 16; ++i) {
            ivec2 q = min(b * 4 + ivec2(i & 3, i >> 2), lsize - 1);
            float v = texelFetch(ao, ivec3(q, layer), 0).r;
            lo = min(lo, v);
            hi = max(hi, v);
        }
    }
    imageStore(importance_out, b, vec4(hi - lo));
}
