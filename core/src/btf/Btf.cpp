#include "lobe/btf/Btf.h"

namespace lobe {

Btf::Btf(int width, int height, Sampling sampling)
    : width_(width), height_(height), sampling_(std::move(sampling)) {
  data_.assign(std::size_t(texelCount()) * stride(), 0.0f);
}

}  // namespace lobe
