use super::*;

// Fixtures compiled with
// `glslc --target-env=vulkan1.3 -fshader-stage=compute` (LEGACY with
// `--target-env=vulkan1.0`, to get SPIR-V 1.0 and `BufferBlock`).
//
// images.comp:
//     layout(local_size_x = 8, local_size_y = 4) in;
//     layout(set = 0, binding = 0) uniform sampler2D color;
//     layout(set = 0, binding = 1, r32f) uniform image2D depth;
//     layout(set = 0, binding = 2, r8) uniform writeonly image2D ao;
//     layout(set = 0, binding = 3) uniform sampler2DArray layers;
//     (main reads color, depth and layers, writes ao)
//
// buffers.comp:
//     layout(constant_id = 3) const int TILE = 12;
//     layout(local_size_x_id = 3, local_size_x = 12, local_size_y = 2) in;
//     layout(std430, set = 1, binding = 0) buffer Samples { float samples[]; };
//     layout(std140, set = 1, binding = 1) uniform Params { vec4 scale; } params;
//     layout(push_constant) uniform Push {
//         float radius; vec2 texel; mat4 proj; int taps[4];
//     } pc;
//     (main reads every member and TILE, writes samples)
//
// legacy.comp:
//     layout(local_size_x = 64) in;
//     layout(set = 0, binding = 0) uniform texture2D tex[4];
//     layout(set = 0, binding = 1) uniform sampler samp;
//     layout(std430, set = 0, binding = 2) buffer Out { float result[]; } out_buf;
//     (main samples tex[1] with samp into out_buf)
/// `images.comp` above, 436 words.
const IMAGES: &[u32] = &[
    0x07230203, 0x00010600, 0x000d000b, 0x00000043, 0x00000000, 0x00020011, 0x00000001, 0x00020011,
    0x00000031, 0x0006000b, 0x00000001, 0x4c534c47, 0x6474732e, 0x3035342e, 0x00000000, 0x0003000e,
    0x00000000, 0x00000001, 0x000a000f, 0x00000005, 0x00000004, 0x6e69616d, 0x00000000, 0x00000010,
    0x0000001a, 0x00000024, 0x0000002f, 0x0000003d, 0x0006014b, 0x00000004, 0x00000026, 0x00000007,
    0x00000008, 0x00000009, 0x00030003, 0x00000002, 0x000001cc, 0x000a0004, 0x475f4c47, 0x4c474f4f,
    0x70635f45, 0x74735f70, 0x5f656c79, 0x656e696c, 0x7269645f, 0x69746365, 0x00006576, 0x00080004,
    0x475f4c47, 0x4c474f4f, 0x6e695f45, 0x64756c63, 0x69645f65, 0x74636572, 0x00657669, 0x00040005,
    0x00000004, 0x6e69616d, 0x00000000, 0x00030005, 0x0000000d, 0x00000070, 0x00080005, 0x00000010,
    0x475f6c67, 0x61626f6c, 0x766e496c, 0x7461636f, 0x496e6f69, 0x00000044, 0x00030005, 0x00000017,
    0x00000064, 0x00040005, 0x0000001a, 0x74706564, 0x00000068, 0x00040005, 0x00000024, 0x6f6c6f63,
    0x00000072, 0x00040005, 0x0000002f, 0x6579616c, 0x00007372, 0x00030005, 0x0000003d, 0x00006f61,
    0x00040047, 0x00000010, 0x0000000b, 0x0000001c, 0x00040047, 0x0000001a, 0x00000022, 0x00000000,
    0x00040047, 0x0000001a, 0x00000021, 0x00000001, 0x00040047, 0x00000024, 0x00000022, 0x00000000,
    0x00040047, 0x00000024, 0x00000021, 0x00000000, 0x00040047, 0x0000002f, 0x00000022, 0x00000000,
    0x00040047, 0x0000002f, 0x00000021, 0x00000003, 0x00040047, 0x0000003d, 0x00000022, 0x00000000,
    0x00040047, 0x0000003d, 0x00000021, 0x00000002, 0x00030047, 0x0000003d, 0x00000019, 0x00020013,
    0x00000002, 0x00030021, 0x00000003, 0x00000002, 0x00040015, 0x00000006, 0x00000020, 0x00000000,
    0x0004002b, 0x00000006, 0x00000007, 0x00000008, 0x0004002b, 0x00000006, 0x00000008, 0x00000004,
    0x0004002b, 0x00000006, 0x00000009, 0x00000001, 0x00040015, 0x0000000a, 0x00000020, 0x00000001,
    0x00040017, 0x0000000b, 0x0000000a, 0x00000002, 0x00040020, 0x0000000c, 0x00000007, 0x0000000b,
    0x00040017, 0x0000000e, 0x00000006, 0x00000003, 0x00040020, 0x0000000f, 0x00000001, 0x0000000e,
    0x0004003b, 0x0000000f, 0x00000010, 0x00000001, 0x00040017, 0x00000011, 0x00000006, 0x00000002,
    0x00030016, 0x00000015, 0x00000020, 0x00040020, 0x00000016, 0x00000007, 0x00000015, 0x00090019,
    0x00000018, 0x00000015, 0x00000001, 0x00000000, 0x00000000, 0x00000000, 0x00000002, 0x00000003,
    0x00040020, 0x00000019, 0x00000000, 0x00000018, 0x0004003b, 0x00000019, 0x0000001a, 0x00000000,
    0x00040017, 0x0000001d, 0x00000015, 0x00000004, 0x0004002b, 0x00000006, 0x0000001f, 0x00000000,
    0x00090019, 0x00000021, 0x00000015, 0x00000001, 0x00000000, 0x00000000, 0x00000000, 0x00000001,
    0x00000000, 0x0003001b, 0x00000022, 0x00000021, 0x00040020, 0x00000023, 0x00000000, 0x00000022,
    0x0004003b, 0x00000023, 0x00000024, 0x00000000, 0x0004002b, 0x0000000a, 0x00000027, 0x00000000,
    0x00090019, 0x0000002c, 0x00000015, 0x00000001, 0x00000000, 0x00000001, 0x00000000, 0x00000001,
    0x00000000, 0x0003001b, 0x0000002d, 0x0000002c, 0x00040020, 0x0000002e, 0x00000000, 0x0000002d,
    0x0004003b, 0x0000002e, 0x0000002f, 0x00000000, 0x0004002b, 0x0000000a, 0x00000032, 0x00000001,
    0x00040017, 0x00000033, 0x0000000a, 0x00000003, 0x00090019, 0x0000003b, 0x00000015, 0x00000001,
    0x00000000, 0x00000000, 0x00000000, 0x00000002, 0x0000000f, 0x00040020, 0x0000003c, 0x00000000,
    0x0000003b, 0x0004003b, 0x0000003c, 0x0000003d, 0x00000000, 0x0006002c, 0x0000000e, 0x00000042,
    0x00000007, 0x00000008, 0x00000009, 0x00050036, 0x00000002, 0x00000004, 0x00000000, 0x00000003,
    0x000200f8, 0x00000005, 0x0004003b, 0x0000000c, 0x0000000d, 0x00000007, 0x0004003b, 0x00000016,
    0x00000017, 0x00000007, 0x0004003d, 0x0000000e, 0x00000012, 0x00000010, 0x0007004f, 0x00000011,
    0x00000013, 0x00000012, 0x00000012, 0x00000000, 0x00000001, 0x0004007c, 0x0000000b, 0x00000014,
    0x00000013, 0x0003003e, 0x0000000d, 0x00000014, 0x0004003d, 0x00000018, 0x0000001b, 0x0000001a,
    0x0004003d, 0x0000000b, 0x0000001c, 0x0000000d, 0x00050062, 0x0000001d, 0x0000001e, 0x0000001b,
    0x0000001c, 0x00050051, 0x00000015, 0x00000020, 0x0000001e, 0x00000000, 0x0004003d, 0x00000022,
    0x00000025, 0x00000024, 0x0004003d, 0x0000000b, 0x00000026, 0x0000000d, 0x00040064, 0x00000021,
    0x00000028, 0x00000025, 0x0007005f, 0x0000001d, 0x00000029, 0x00000028, 0x00000026, 0x00000002,
    0x00000027, 0x00050051, 0x00000015, 0x0000002a, 0x00000029, 0x00000000, 0x00050081, 0x00000015,
    0x0000002b, 0x00000020, 0x0000002a, 0x0004003d, 0x0000002d, 0x00000030, 0x0000002f, 0x0004003d,
    0x0000000b, 0x00000031, 0x0000000d, 0x00050051, 0x0000000a, 0x00000034, 0x00000031, 0x00000000,
    0x00050051, 0x0000000a, 0x00000035, 0x00000031, 0x00000001, 0x00060050, 0x00000033, 0x00000036,
    0x00000034, 0x00000035, 0x00000032, 0x00040064, 0x0000002c, 0x00000037, 0x00000030, 0x0007005f,
    0x0000001d, 0x00000038, 0x00000037, 0x00000036, 0x00000002, 0x00000027, 0x00050051, 0x00000015,
    0x00000039, 0x00000038, 0x00000000, 0x00050081, 0x00000015, 0x0000003a, 0x0000002b, 0x00000039,
    0x0003003e, 0x00000017, 0x0000003a, 0x0004003d, 0x0000003b, 0x0000003e, 0x0000003d, 0x0004003d,
    0x0000000b, 0x0000003f, 0x0000000d, 0x0004003d, 0x00000015, 0x00000040, 0x00000017, 0x00070050,
    0x0000001d, 0x00000041, 0x00000040, 0x00000040, 0x00000040, 0x00000040, 0x00040063, 0x0000003e,
    0x0000003f, 0x00000041, 0x000100fd, 0x00010038,
];
/// `buffers.comp` above, 502 words.
const BUFFERS: &[u32] = &[
    0x07230203, 0x00010600, 0x000d000b, 0x00000045, 0x00000000, 0x00020011, 0x00000001, 0x0006000b,
    0x00000001, 0x4c534c47, 0x6474732e, 0x3035342e, 0x00000000, 0x0003000e, 0x00000000, 0x00000001,
    0x0009000f, 0x00000005, 0x00000004, 0x6e69616d, 0x00000000, 0x0000000e, 0x00000017, 0x00000022,
    0x00000039, 0x0006014b, 0x00000004, 0x00000026, 0x00000007, 0x00000008, 0x00000009, 0x00030003,
    0x00000002, 0x000001cc, 0x000a0004, 0x475f4c47, 0x4c474f4f, 0x70635f45, 0x74735f70, 0x5f656c79,
    0x656e696c, 0x7269645f, 0x69746365, 0x00006576, 0x00080004, 0x475f4c47, 0x4c474f4f, 0x6e695f45,
    0x64756c63, 0x69645f65, 0x74636572, 0x00657669, 0x00040005, 0x00000004, 0x6e69616d, 0x00000000,
    0x00030005, 0x0000000b, 0x00000069, 0x00080005, 0x0000000e, 0x475f6c67, 0x61626f6c, 0x766e496c,
    0x7461636f, 0x496e6f69, 0x00000044, 0x00040005, 0x00000015, 0x706d6153, 0x0073656c, 0x00050006,
    0x00000015, 0x00000000, 0x706d6173, 0x0073656c, 0x00030005, 0x00000017, 0x00000000, 0x00040005,
    0x00000020, 0x68737550, 0x00000000, 0x00050006, 0x00000020, 0x00000000, 0x69646172, 0x00007375,
    0x00050006, 0x00000020, 0x00000001, 0x65786574, 0x0000006c, 0x00050006, 0x00000020, 0x00000002,
    0x6a6f7270, 0x00000000, 0x00050006, 0x00000020, 0x00000003, 0x73706174, 0x00000000, 0x00030005,
    0x00000022, 0x00006370, 0x00040005, 0x00000037, 0x61726150, 0x0000736d, 0x00050006, 0x00000037,
    0x00000000, 0x6c616373, 0x00000065, 0x00040005, 0x00000039, 0x61726170, 0x0000736d, 0x00040005,
    0x0000003d, 0x454c4954, 0x00000000, 0x00040047, 0x00000007, 0x00000001, 0x00000003, 0x00040047,
    0x0000000e, 0x0000000b, 0x0000001c, 0x00040047, 0x00000014, 0x00000006, 0x00000004, 0x00050048,
    0x00000015, 0x00000000, 0x00000023, 0x00000000, 0x00030047, 0x00000015, 0x00000002, 0x00040047,
    0x00000017, 0x00000022, 0x00000001, 0x00040047, 0x00000017, 0x00000021, 0x00000000, 0x00040047,
    0x0000001f, 0x00000006, 0x00000004, 0x00050048, 0x00000020, 0x00000000, 0x00000023, 0x00000000,
    0x00050048, 0x00000020, 0x00000001, 0x00000023, 0x00000008, 0x00040048, 0x00000020, 0x00000002,
    0x00000005, 0x00050048, 0x00000020, 0x00000002, 0x00000023, 0x00000010, 0x00050048, 0x00000020,
    0x00000002, 0x00000007, 0x00000010, 0x00050048, 0x00000020, 0x00000003, 0x00000023, 0x00000050,
    0x00030047, 0x00000020, 0x00000002, 0x00050048, 0x00000037, 0x00000000, 0x00000023, 0x00000000,
    0x00030047, 0x00000037, 0x00000002, 0x00040047, 0x00000039, 0x00000022, 0x00000001, 0x00040047,
    0x00000039, 0x00000021, 0x00000001, 0x00040047, 0x0000003d, 0x00000001, 0x00000003, 0x00040047,
    0x00000043, 0x00000001, 0x00000003, 0x00020013, 0x00000002, 0x00030021, 0x00000003, 0x00000002,
    0x00040015, 0x00000006, 0x00000020, 0x00000000, 0x00040032, 0x00000006, 0x00000007, 0x0000000c,
    0x0004002b, 0x00000006, 0x00000008, 0x00000002, 0x0004002b, 0x00000006, 0x00000009, 0x00000001,
    0x00040020, 0x0000000a, 0x00000007, 0x00000006, 0x00040017, 0x0000000c, 0x00000006, 0x00000003,
    0x00040020, 0x0000000d, 0x00000001, 0x0000000c, 0x0004003b, 0x0000000d, 0x0000000e, 0x00000001,
    0x0004002b, 0x00000006, 0x0000000f, 0x00000000, 0x00040020, 0x00000010, 0x00000001, 0x00000006,
    0x00030016, 0x00000013, 0x00000020, 0x0003001d, 0x00000014, 0x00000013, 0x0003001e, 0x00000015,
    0x00000014, 0x00040020, 0x00000016, 0x0000000c, 0x00000015, 0x0004003b, 0x00000016, 0x00000017,
    0x0000000c, 0x00040015, 0x00000018, 0x00000020, 0x00000001, 0x0004002b, 0x00000018, 0x00000019,
    0x00000000, 0x00040017, 0x0000001b, 0x00000013, 0x00000002, 0x00040017, 0x0000001c, 0x00000013,
    0x00000004, 0x00040018, 0x0000001d, 0x0000001c, 0x00000004, 0x0004002b, 0x00000006, 0x0000001e,
    0x00000004, 0x0004001c, 0x0000001f, 0x00000018, 0x0000001e, 0x0006001e, 0x00000020, 0x00000013,
    0x0000001b, 0x0000001d, 0x0000001f, 0x00040020, 0x00000021, 0x00000009, 0x00000020, 0x0004003b,
    0x00000021, 0x00000022, 0x00000009, 0x00040020, 0x00000023, 0x00000009, 0x00000013, 0x0004002b,
    0x00000018, 0x00000026, 0x00000001, 0x0004002b, 0x00000018, 0x0000002a, 0x00000002, 0x0004002b,
    0x00000018, 0x0000002e, 0x00000003, 0x0004002b, 0x00000006, 0x00000030, 0x00000003, 0x00040020,
    0x00000032, 0x00000009, 0x00000018, 0x0003001e, 0x00000037, 0x0000001c, 0x00040020, 0x00000038,
    0x00000002, 0x00000037, 0x0004003b, 0x00000038, 0x00000039, 0x00000002, 0x00040020, 0x0000003a,
    0x00000002, 0x00000013, 0x00040032, 0x00000018, 0x0000003d, 0x0000000c, 0x00040020, 0x00000041,
    0x0000000c, 0x00000013, 0x00040032, 0x00000006, 0x00000043, 0x0000000c, 0x00060033, 0x0000000c,
    0x00000044, 0x00000043, 0x00000008, 0x00000009, 0x00050036, 0x00000002, 0x00000004, 0x00000000,
    0x00000003, 0x000200f8, 0x00000005, 0x0004003b, 0x0000000a, 0x0000000b, 0x00000007, 0x00050041,
    0x00000010, 0x00000011, 0x0000000e, 0x0000000f, 0x0004003d, 0x00000006, 0x00000012, 0x00000011,
    0x0003003e, 0x0000000b, 0x00000012, 0x0004003d, 0x00000006, 0x0000001a, 0x0000000b, 0x00050041,
    0x00000023, 0x00000024, 0x00000022, 0x00000019, 0x0004003d, 0x00000013, 0x00000025, 0x00000024,
    0x00060041, 0x00000023, 0x00000027, 0x00000022, 0x00000026, 0x0000000f, 0x0004003d, 0x00000013,
    0x00000028, 0x00000027, 0x00050081, 0x00000013, 0x00000029, 0x00000025, 0x00000028, 0x00070041,
    0x00000023, 0x0000002b, 0x00000022, 0x0000002a, 0x00000019, 0x0000000f, 0x0004003d, 0x00000013,
    0x0000002c, 0x0000002b, 0x00050081, 0x00000013, 0x0000002d, 0x00000029, 0x0000002c, 0x0004003d,
    0x00000006, 0x0000002f, 0x0000000b, 0x000500c7, 0x00000006, 0x00000031, 0x0000002f, 0x00000030,
    0x00060041, 0x00000032, 0x00000033, 0x00000022, 0x0000002e, 0x00000031, 0x0004003d, 0x00000018,
    0x00000034, 0x00000033, 0x0004006f, 0x00000013, 0x00000035, 0x00000034, 0x00050081, 0x00000013,
    0x00000036, 0x0000002d, 0x00000035, 0x00060041, 0x0000003a, 0x0000003b, 0x00000039, 0x00000019,
    0x0000000f, 0x0004003d, 0x00000013, 0x0000003c, 0x0000003b, 0x0004006f, 0x00000013, 0x0000003e,
    0x0000003d, 0x00050085, 0x00000013, 0x0000003f, 0x0000003c, 0x0000003e, 0x00050081, 0x00000013,
    0x00000040, 0x00000036, 0x0000003f, 0x00060041, 0x00000041, 0x00000042, 0x00000017, 0x00000019,
    0x0000001a, 0x0003003e, 0x00000042, 0x00000040, 0x000100fd, 0x00010038,
];
/// `legacy.comp` above, 311 words.
const LEGACY: &[u32] = &[
    0x07230203, 0x00010000, 0x000d000b, 0x0000002e, 0x00000000, 0x00020011, 0x00000001, 0x0006000b,
    0x00000001, 0x4c534c47, 0x6474732e, 0x3035342e, 0x00000000, 0x0003000e, 0x00000000, 0x00000001,
    0x0006000f, 0x00000005, 0x00000004, 0x6e69616d, 0x00000000, 0x0000000f, 0x00060010, 0x00000004,
    0x00000011, 0x00000040, 0x00000001, 0x00000001, 0x00030003, 0x00000002, 0x000001cc, 0x000a0004,
    0x475f4c47, 0x4c474f4f, 0x70635f45, 0x74735f70, 0x5f656c79, 0x656e696c, 0x7269645f, 0x69746365,
    0x00006576, 0x00080004, 0x475f4c47, 0x4c474f4f, 0x6e695f45, 0x64756c63, 0x69645f65, 0x74636572,
    0x00657669, 0x00040005, 0x00000004, 0x6e69616d, 0x00000000, 0x00030005, 0x00000008, 0x0074754f,
    0x00050006, 0x00000008, 0x00000000, 0x75736572, 0x0000746c, 0x00040005, 0x0000000a, 0x5f74756f,
    0x00667562, 0x00080005, 0x0000000f, 0x4c5f6c67, 0x6c61636f, 0x6f766e49, 0x69746163, 0x6e496e6f,
    0x00786564, 0x00030005, 0x00000015, 0x00786574, 0x00040005, 0x0000001c, 0x706d6173, 0x00000000,
    0x00040047, 0x00000007, 0x00000006, 0x00000004, 0x00050048, 0x00000008, 0x00000000, 0x00000023,
    0x00000000, 0x00030047, 0x00000008, 0x00000003, 0x00040047, 0x0000000a, 0x00000022, 0x00000000,
    0x00040047, 0x0000000a, 0x00000021, 0x00000002, 0x00040047, 0x0000000f, 0x0000000b, 0x0000001d,
    0x00040047, 0x00000015, 0x00000022, 0x00000000, 0x00040047, 0x00000015, 0x00000021, 0x00000000,
    0x00040047, 0x0000001c, 0x00000022, 0x00000000, 0x00040047, 0x0000001c, 0x00000021, 0x00000001,
    0x00040047, 0x0000002d, 0x0000000b, 0x00000019, 0x00020013, 0x00000002, 0x00030021, 0x00000003,
    0x00000002, 0x00030016, 0x00000006, 0x00000020, 0x0003001d, 0x00000007, 0x00000006, 0x0003001e,
    0x00000008, 0x00000007, 0x00040020, 0x00000009, 0x00000002, 0x00000008, 0x0004003b, 0x00000009,
    0x0000000a, 0x00000002, 0x00040015, 0x0000000b, 0x00000020, 0x00000001, 0x0004002b, 0x0000000b,
    0x0000000c, 0x00000000, 0x00040015, 0x0000000d, 0x00000020, 0x00000000, 0x00040020, 0x0000000e,
    0x00000001, 0x0000000d, 0x0004003b, 0x0000000e, 0x0000000f, 0x00000001, 0x00090019, 0x00000011,
    0x00000006, 0x00000001, 0x00000000, 0x00000000, 0x00000000, 0x00000001, 0x00000000, 0x0004002b,
    0x0000000d, 0x00000012, 0x00000004, 0x0004001c, 0x00000013, 0x00000011, 0x00000012, 0x00040020,
    0x00000014, 0x00000000, 0x00000013, 0x0004003b, 0x00000014, 0x00000015, 0x00000000, 0x0004002b,
    0x0000000b, 0x00000016, 0x00000001, 0x00040020, 0x00000017, 0x00000000, 0x00000011, 0x0002001a,
    0x0000001a, 0x00040020, 0x0000001b, 0x00000000, 0x0000001a, 0x0004003b, 0x0000001b, 0x0000001c,
    0x00000000, 0x0003001b, 0x0000001e, 0x00000011, 0x00040017, 0x00000020, 0x00000006, 0x00000002,
    0x0004002b, 0x00000006, 0x00000021, 0x3f000000, 0x0005002c, 0x00000020, 0x00000022, 0x00000021,
    0x00000021, 0x00040017, 0x00000023, 0x00000006, 0x00000004, 0x0004002b, 0x00000006, 0x00000024,
    0x00000000, 0x0004002b, 0x0000000d, 0x00000026, 0x00000000, 0x00040020, 0x00000028, 0x00000002,
    0x00000006, 0x00040017, 0x0000002a, 0x0000000d, 0x00000003, 0x0004002b, 0x0000000d, 0x0000002b,
    0x00000040, 0x0004002b, 0x0000000d, 0x0000002c, 0x00000001, 0x0006002c, 0x0000002a, 0x0000002d,
    0x0000002b, 0x0000002c, 0x0000002c, 0x00050036, 0x00000002, 0x00000004, 0x00000000, 0x00000003,
    0x000200f8, 0x00000005, 0x0004003d, 0x0000000d, 0x00000010, 0x0000000f, 0x00050041, 0x00000017,
    0x00000018, 0x00000015, 0x00000016, 0x0004003d, 0x00000011, 0x00000019, 0x00000018, 0x0004003d,
    0x0000001a, 0x0000001d, 0x0000001c, 0x00050056, 0x0000001e, 0x0000001f, 0x00000019, 0x0000001d,
    0x00070058, 0x00000023, 0x00000025, 0x0000001f, 0x00000022, 0x00000002, 0x00000024, 0x00050051,
    0x00000006, 0x00000027, 0x00000025, 0x00000000, 0x00060041, 0x00000028, 0x00000029, 0x0000000a,
    0x0000000c, 0x00000010, 0x0003003e, 0x00000029, 0x00000027, 0x000100fd, 0x00010038,
];

fn bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

fn binding(r: &Reflection, set: u32, binding: u32) -> &ReflectedBinding {
    r.bindings
        .iter()
        .find(|b| (b.set, b.binding) == (set, binding))
        .expect("binding present")
}

#[test]
fn images() {
    let r = reflect(&bytes(IMAGES)).unwrap();
    assert_eq!(r.entry_point, "main");
    assert_eq!(r.local_size, [8, 4, 1]);
    assert_eq!(r.push_constant_size, 0);
    assert!(r.spec_constants.is_empty());
    let sets: Vec<_> = r.bindings.iter().map(|b| (b.set, b.binding)).collect();
    assert_eq!(sets, [(0, 0), (0, 1), (0, 2), (0, 3)]);

    let color = binding(&r, 0, 0);
    assert_eq!(color.kind, DescriptorKind::CombinedImageSampler);
    assert_eq!((color.name.as_str(), color.count), ("color", 1));
    assert_eq!(
        (color.dim, color.arrayed, color.storage_format),
        (Some(1), false, None)
    );

    let depth = binding(&r, 0, 1);
    assert_eq!(depth.kind, DescriptorKind::StorageImage);
    assert_eq!(depth.storage_format, Some(vk::Format::R32_SFLOAT));
    assert_eq!(depth.name, "depth");

    let ao = binding(&r, 0, 2);
    assert_eq!(ao.kind.vk_type(), vk::DescriptorType::STORAGE_IMAGE);
    assert_eq!(ao.storage_format, Some(vk::Format::R8_UNORM));

    let layers = binding(&r, 0, 3);
    assert_eq!(layers.kind, DescriptorKind::CombinedImageSampler);
    assert_eq!((layers.dim, layers.arrayed), (Some(1), true));
}

#[test]
fn buffers_push_constants_and_spec_constants() {
    let r = reflect(&bytes(BUFFERS)).unwrap();
    assert_eq!(
        r.local_size,
        [12, 2, 1],
        "LocalSizeId resolves to the spec default"
    );
    let samples = binding(&r, 1, 0);
    assert_eq!(samples.kind, DescriptorKind::StorageBuffer);
    assert_eq!((samples.dim, samples.count), (None, 1));
    let params = binding(&r, 1, 1);
    assert_eq!(params.kind.vk_type(), vk::DescriptorType::UNIFORM_BUFFER);
    assert_eq!(params.name, "params");
    // float @0, vec2 @8, mat4 @16 (64 bytes), int[4] @80 (stride 4).
    assert_eq!(r.push_constant_size, 96);
    let tile = SpecConstant {
        id: 3,
        name: "TILE".into(),
        default: SpecValue::I32(12),
    };
    assert_eq!(r.spec_constants, [tile]);
}

#[test]
fn push_constant_members_carry_offsets_sizes_and_types() {
    let r = reflect(&bytes(BUFFERS)).unwrap();
    let member = |offset, size, kind, components, array| PushMember {
        offset,
        size,
        kind,
        components,
        array,
    };
    let taps = ArrayLayout { len: 4, stride: 4 };
    assert_eq!(
        r.push_constants,
        [
            member(0, 4, ScalarKind::F32, 1, None),
            member(8, 8, ScalarKind::F32, 2, None),
            member(16, 64, ScalarKind::F32, 16, None),
            member(80, 16, ScalarKind::I32, 1, Some(taps)),
        ]
    );
    let end = r.push_constants.last().map(|m| m.offset + m.size);
    assert_eq!(end, Some(r.push_constant_size));
    assert!(reflect(&bytes(IMAGES)).unwrap().push_constants.is_empty());
}

/// A push block `{ uint; ivec3; mat2; float; Inner }` declared for
/// `entry`, members listed out of offset order, `Inner` a struct.
fn push_block(entry: (u16, &[u32])) -> Vec<u8> {
    let offset = |index, at| [20, index, decoration::OFFSET, at];
    module(&[
        entry,
        (op::EXECUTION_MODE, &[1, MODE_LOCAL_SIZE, 1, 1, 1]),
        (op::MEMBER_DECORATE, &offset(0, 0)),
        (op::MEMBER_DECORATE, &offset(1, 16)),
        (op::MEMBER_DECORATE, &offset(2, 32)),
        (op::MEMBER_DECORATE, &[20, 2, decoration::MATRIX_STRIDE, 8]),
        (op::MEMBER_DECORATE, &offset(3, 48)),
        (op::MEMBER_DECORATE, &offset(4, 64)),
        (op::MEMBER_DECORATE, &[19, 0, decoration::OFFSET, 0]),
        (op::TYPE_FLOAT, &[10, 32]),
        (op::TYPE_INT, &[11, 32, 0]),
        (op::TYPE_INT, &[12, 32, 1]),
        (op::TYPE_VECTOR, &[13, 12, 3]),
        (op::TYPE_VECTOR, &[14, 10, 2]),
        (op::TYPE_MATRIX, &[15, 14, 2]),
        (op::TYPE_STRUCT, &[19, 10]),
        (op::TYPE_STRUCT, &[20, 11, 13, 15, 10, 19]),
        (op::TYPE_POINTER, &[21, storage::PUSH_CONSTANT, 20]),
        (op::VARIABLE, &[21, 22, storage::PUSH_CONSTANT]),
    ])
}

#[test]
fn push_members_of_integer_vector_matrix_and_struct_types() {
    let r = reflect(&push_block((op::ENTRY_POINT, &[5, 1, MAIN, 0]))).unwrap();
    let kinds: Vec<_> = r
        .push_constants
        .iter()
        .map(|m| (m.offset, m.size, m.kind, m.components))
        .collect();
    assert_eq!(
        kinds,
        [
            (0, 4, ScalarKind::U32, 1),
            (16, 12, ScalarKind::I32, 3),
            (32, 16, ScalarKind::F32, 4),
            (48, 4, ScalarKind::F32, 1),
            (64, 4, ScalarKind::Other, 0),
        ]
    );
    assert!(r.push_constants.iter().all(|m| m.array.is_none()));
    assert_eq!(r.push_constant_size, 68);
}

#[test]
fn graphics_stages_reflect_only_with_reflect_any_stage() {
    const VERTEX: u32 = 0;
    let vertex = push_block((op::ENTRY_POINT, &[VERTEX, 1, MAIN, 0]));
    assert_eq!(reflect(&vertex), Err(ReflectError::NoComputeEntryPoint));
    let r = reflect_any_stage(&vertex).unwrap();
    assert_eq!((r.entry_point.as_str(), r.local_size), ("main", [0; 3]));
    assert_eq!((r.push_constant_size, r.push_constants.len()), (68, 5));
    // A compute module reflects the same either way.
    let compute = bytes(BUFFERS);
    assert_eq!(reflect_any_stage(&compute), reflect(&compute));
    assert_eq!(
        reflect_any_stage(&module(&[])),
        Err(ReflectError::NoEntryPoint)
    );
}

#[test]
fn spirv_1_0_buffer_block_arrays_and_workgroup_size() {
    let r = reflect(&bytes(LEGACY)).unwrap();
    assert_eq!(r.local_size, [64, 1, 1]);
    let tex = binding(&r, 0, 0);
    assert_eq!(
        (tex.kind, tex.count, tex.dim),
        (DescriptorKind::SampledImage, 4, Some(1))
    );
    assert_eq!(binding(&r, 0, 1).kind, DescriptorKind::Sampler);
    let out = binding(&r, 0, 2);
    assert_eq!(
        (out.kind, out.name.as_str()),
        (DescriptorKind::StorageBuffer, "out_buf")
    );
}

#[test]
fn big_endian_binary_reflects_the_same() {
    let swapped: Vec<u8> = IMAGES.iter().flat_map(|w| w.to_be_bytes()).collect();
    assert_eq!(reflect(&swapped), reflect(&bytes(IMAGES)));
}

#[test]
fn rejects_non_spirv() {
    assert_eq!(reflect(&[]), Err(ReflectError::NotSpirv));
    assert_eq!(reflect(&[0; 20]), Err(ReflectError::NotSpirv));
    assert_eq!(reflect(&[1, 2, 3]), Err(ReflectError::NotWordAligned(3)));
    let header = |version| bytes(&[MAGIC, version, 0, 1, 0]);
    assert_eq!(
        reflect(&header(0x0001_0000)),
        Err(ReflectError::NoComputeEntryPoint)
    );
    let v2 = Err(ReflectError::UnsupportedVersion { major: 2, minor: 0 });
    assert_eq!(reflect(&header(0x0002_0000)), v2);
    assert_eq!(
        reflect(&bytes(&[MAGIC, 0x0001_0000])),
        Err(ReflectError::Truncated { offset: 2 })
    );
}

/// Assembles a SPIR-V 1.0 module from `(opcode, operands)` pairs.
fn module(instructions: &[(u16, &[u32])]) -> Vec<u8> {
    let mut words = vec![MAGIC, 0x0001_0000, 0, 100, 0];
    for (opcode, operands) in instructions {
        words.push(((operands.len() as u32 + 1) << 16) | u32::from(*opcode));
        words.extend_from_slice(operands);
    }
    bytes(&words)
}

/// `main` as a literal string operand.
const MAIN: u32 = u32::from_le_bytes(*b"main");

#[test]
fn literal_local_size_and_bad_word_counts() {
    let entry: (u16, &[u32]) = (op::ENTRY_POINT, &[5, 1, MAIN, 0]);
    let size: (u16, &[u32]) = (op::EXECUTION_MODE, &[1, MODE_LOCAL_SIZE, 16, 16, 1]);
    assert_eq!(
        reflect(&module(&[entry, size])).unwrap().local_size,
        [16, 16, 1]
    );
    assert_eq!(reflect(&module(&[entry])), Err(ReflectError::NoLocalSize));

    let mut zero = module(&[entry]);
    zero.extend_from_slice(&0u32.to_le_bytes());
    assert_eq!(
        reflect(&zero),
        Err(ReflectError::Malformed {
            offset: 10,
            opcode: 0
        })
    );
    let mut huge = module(&[entry]);
    huge.extend_from_slice(&u32::MAX.to_le_bytes());
    assert_eq!(reflect(&huge), Err(ReflectError::Truncated { offset: 10 }));
}

#[test]
fn self_referential_block_is_an_error_not_a_stack_overflow() {
    let r = reflect(&module(&[
        (op::ENTRY_POINT, &[5, 1, MAIN, 0]),
        (op::EXECUTION_MODE, &[1, MODE_LOCAL_SIZE, 1, 1, 1]),
        (op::MEMBER_DECORATE, &[2, 0, decoration::OFFSET, 0]),
        (op::TYPE_STRUCT, &[2, 2]),
        (op::TYPE_POINTER, &[3, storage::PUSH_CONSTANT, 2]),
        (op::VARIABLE, &[3, 4, storage::PUSH_CONSTANT]),
    ]));
    assert_eq!(r, Err(too_deep()));
}

#[test]
fn every_truncation_is_handled() {
    for fixture in [IMAGES, BUFFERS, LEGACY] {
        let full = bytes(fixture);
        for len in 0..full.len() {
            let _ = reflect(&full[..len]);
        }
    }
}

#[test]
fn random_corruption_never_panics() {
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for fixture in [IMAGES, BUFFERS, LEGACY] {
        let original = bytes(fixture);
        for _ in 0..3000 {
            let mut corrupt = original.clone();
            for _ in 0..1 + next() % 4 {
                let at = (next() % corrupt.len() as u64) as usize;
                corrupt[at] ^= 1 << (next() % 8);
            }
            // Whole-word garbage reaches ids, counts and word counts that
            // single bit flips rarely do.
            let word = (next() % fixture.len() as u64) as usize * 4;
            corrupt[word..word + 4].copy_from_slice(&(next() as u32).to_le_bytes());
            let _ = reflect(&corrupt);
        }
    }
}
