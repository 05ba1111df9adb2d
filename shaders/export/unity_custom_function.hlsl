
// Unity Shader Graph: a Custom Function node (Type File, Name LobeReconstruct,
// precision Float) calls LobeReconstruct_float. Inputs: uv (Vector 2), l and v
// (Vector 3, tangent frame, z = normal), the three Texture 2D Array inputs named
// below (Blackboard properties or passed in) and, where the export has section
// 6.3's S, the Texture 2D input lobeSynthesis; an input of an array this export
// does not have is not read. Output: rho (Vector 3).
void LobeReconstruct_float(float2 uv, float3 l, float3 v, UnityTexture2DArray lobeCoefficients,
                           UnityTexture2DArray lobeCentres, UnityTexture2DArray lobeAlphas,
#if LOBE_SYNTHESIS
                           UnityTexture2D lobeSynthesis,
#endif
                           out float3 rho) {
  LOBE_FETCH_TEXEL(uv);
  rho = lobeReconstructFetched(l, v);
}
