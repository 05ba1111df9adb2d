// Unity (Shader Graph Custom Function, File mode): the arrays arrive as the node's
// Texture 2D Array inputs, UnityTexture2DArray structs that carry the texture's own
// sampler (sampler<Name>, set by the texture's import settings: Trilinear, Repeat),
// and section 6.3's S as a Texture 2D input (UnityTexture2D, imported without mips,
// Point). Nothing is declared at file scope, so Blackboard properties of the same
// names cannot collide with this file. Unity counts texel rows from the bottom of an
// image and regenerates mips by averaging: the exact fetches through S flip rows and
// compute S's mips from its finest level (export/synthesis.glsl).
#define LOBE_NO_TEXTURE_DECLARATIONS 1
#define LOBE_ROWS_FROM_BOTTOM 1
#define LOBE_SYNTHESIS_FROM_FINEST 1
#define LOBE_FETCH(T, uv, layer) SAMPLE_TEXTURE2D_ARRAY(T.tex, T.samplerstate, uv, float(layer))
#define LOBE_FETCH_AT(T, texel, layer, level) LOAD_TEXTURE2D_ARRAY_LOD(T.tex, texel, layer, level)
#define LOBE_SYNTHESIS_AT(texel, level) LOAD_TEXTURE2D_LOD(lobeSynthesis.tex, texel, level).xy
