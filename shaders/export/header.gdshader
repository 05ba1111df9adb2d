// Godot 4 header of a generated export shader (core/export/ShaderGenerator): a
// spatial material that reconstructs the BTF per light in light(). The parameter
// texture arrays are Texture2DArray resources built from the export's atlases with
// the fitted mips (README.md of the export, godot/lobe_import.gd).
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
uniform vec2 lobe_tiling = vec2(1.0, 1.0);  // repeats of the sample (or the surface) over the mesh's uv
#if LOBE_SYNTHESIS
// Section 6.3's coordinate map S (textures/synthesis.exr as an RG half image with its
// mips): the surface's texel p shows the arrays' texel S(p).
uniform sampler2D lobeSynthesis : filter_nearest_mipmap, repeat_enable;
#endif

// Godot has no mutable globals: the uv comes from the vertex stage, the tangent
// frame and the mip level from the fragment stage (light() has no TANGENT, and it
// runs once per light, in control flow that may diverge: its fetches take the
// level explicitly, computed in fragment() from the uv's derivatives).
varying vec2 lobe_uv;
varying vec3 lobe_tangent;
varying vec3 lobe_binormal;
varying float lobe_lod;
#if LOBE_SYNTHESIS
// Through S, Godot's light() reads the arrays at the sample uv that fragment() found
// through S at the nearest surface texel of the level of detail, the hardware filter
// then blending that texel's sample neighbours (not the surface's: docs/EXPORT.md).
varying vec2 lobe_sample_uv;
#define lobe_fetch_uv lobe_sample_uv
#else
#define lobe_fetch_uv lobe_uv
#endif
#define LOBE_FETCH(tex, uv, layer) textureLod(tex, vec3(uv, float(layer)), lobe_lod)
