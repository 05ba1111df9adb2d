// Unreal Engine (Custom material node): the arrays arrive as the node's texture
// object inputs, which exist only inside the node's generated function as
// `Texture2DArray <Name>` and `SamplerState <Name>Sampler` (section 6.3's S as
// `Texture2D lobeSynthesis`, imported without mips). The include declares no
// textures; the node's Code expands LOBE_FETCH_TEXEL(uv) there, where they are in
// scope. Unreal regenerates mips by averaging: the fetches through S compute S's
// mips from its finest level (export/synthesis.glsl).
#define LOBE_NO_TEXTURE_DECLARATIONS 1
#define LOBE_SYNTHESIS_FROM_FINEST 1
#define LOBE_FETCH(T, uv, layer) T.Sample(T##Sampler, float3(uv, float(layer)))
