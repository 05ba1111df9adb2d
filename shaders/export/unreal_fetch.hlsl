// Unreal Engine (Custom material node): the arrays arrive as the node's texture
// object inputs, which exist only inside the node's generated function as
// `Texture2DArray <Name>` and `SamplerState <Name>Sampler`. The include declares no
// textures; the node's Code expands LOBE_FETCH_TEXEL(uv) there, where they are in scope.
#define LOBE_NO_TEXTURE_DECLARATIONS 1
#define LOBE_FETCH(T, uv, layer) T.Sample(T##Sampler, float3(uv, float(layer)))
