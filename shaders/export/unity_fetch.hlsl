// Unity (Shader Graph Custom Function, File mode): the arrays arrive as the node's
// Texture 2D Array inputs, UnityTexture2DArray structs that carry the texture's own
// sampler (sampler<Name>, set by the texture's import settings: Trilinear, Repeat).
// Nothing is declared at file scope, so Blackboard properties of the same names
// cannot collide with this file.
#define LOBE_NO_TEXTURE_DECLARATIONS 1
#define LOBE_FETCH(T, uv, layer) SAMPLE_TEXTURE2D_ARRAY(T.tex, T.samplerstate, uv, float(layer))
