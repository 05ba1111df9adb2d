
// Unity Shader Graph: a Custom Function node (Type File, Name LobeReconstruct,
// precision Float) calls LobeReconstruct_float. uv, l and v as in lobeReconstruct;
// the arrays are the global lobeCoefficients, lobeCentres, lobeAlphas and
// lobeSampler declared above (set them from a script or the material).
void LobeReconstruct_float(float2 uv, float3 l, float3 v, out float3 rho) {
  rho = lobeReconstruct(uv, l, v);
}
