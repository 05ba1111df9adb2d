// Godot 4 header of a generated export shader (core/export/ShaderGenerator): a
// spatial material that reconstructs the BTF per light in light(). The parameter
// texture arrays are Texture2DArray resources imported from the export's atlases
// (README.md of the export); their mips must be the export's mips.
shader_type spatial;

#if LOBE_HAS_COEFFICIENTS
uniform sampler2DArray lobeCoefficients : filter_linear_mipmap, repeat_enable;
#endif
#if LOBE_HAS_CENTRES
uniform sampler2DArray lobeCentres : filter_linear_mipmap, repeat_enable;
#endif
#if LOBE_HAS_ALPHAS
uniform sampler2DArray lobeAlphas : filter_linear_mipmap, repeat_enable;
#endif
uniform vec2 lobe_tiling = vec2(1.0, 1.0);  // repeats of the sample over the mesh's uv

// Godot has no mutable globals: the uv comes from the vertex stage, the tangent
// frame from the fragment stage (light() has no TANGENT).
varying vec2 lobe_uv;
varying vec3 lobe_tangent;
varying vec3 lobe_binormal;
#define LOBE_SET_UV(uv)
#define LOBE_FETCH(tex, layer) texture(tex, vec3(lobe_uv, float(layer)))
