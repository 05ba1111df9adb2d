#pragma once
// An in-memory BTF in texel-major order: the ABRDF of one texel (all K pairs,
// RGB) is contiguous, which is the access pattern of the per-texel fitter.

#include <cstddef>
#include <string>
#include <vector>

#include "lobe/btf/Sampling.h"

namespace lobe {

class Btf {
 public:
  static constexpr int kChannels = 3;

  Btf() = default;
  Btf(int width, int height, Sampling sampling);

  int width() const { return width_; }
  int height() const { return height_; }
  int texelCount() const { return width_ * height_; }
  const Sampling& sampling() const { return sampling_; }
  int pairCount() const { return sampling_.pairCount(); }

  // rho_t: K x 3 floats, pair-major, channel fastest.
  float* abrdf(int texel) { return data_.data() + std::size_t(texel) * stride(); }
  const float* abrdf(int texel) const { return data_.data() + std::size_t(texel) * stride(); }
  float& at(int texel, int k, int c) { return abrdf(texel)[k * kChannels + c]; }
  float at(int texel, int k, int c) const { return abrdf(texel)[k * kChannels + c]; }
  std::size_t stride() const { return std::size_t(pairCount()) * kChannels; }

  std::vector<float>& data() { return data_; }
  const std::vector<float>& data() const { return data_; }

  // Bytes of the raw data as 8-bit-free half floats, the paper's reference for
  // the compression ratio (section 7.1 stores everything as half floats).
  std::size_t rawBytesHalf() const { return data_.size() * 2; }

  std::string name;  // where it came from, for messages

 private:
  int width_ = 0;
  int height_ = 0;
  Sampling sampling_;
  std::vector<float> data_;
};

}  // namespace lobe
