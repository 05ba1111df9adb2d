// Helpers of every generated export shader, in the vocabulary common/srbf.glsl uses.

// A blend of unit centres is shorter than 1 (and a stored one is unit only to half
// precision): normalise like model::evaluate, with its guard (ModelConstants.h).
vec3 lobeCentreNormalise(vec3 xi) {
  return xi / max(length(xi), float(LOBE_CENTRE_NORM_MIN));
}
