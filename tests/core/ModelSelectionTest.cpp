// lobe fit --target-se: J, Np and the parameterization from an error budget,
// checked on the generator's default material (pebble-grain leather: cast
// shadows and highlights) against direct trial fits.

#include "lobe/fit/ModelSelection.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "lobe/btf/TexelStore.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/io/StoreBuild.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"

namespace lobe {
namespace {

class ModelSelection : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::temp_directory_path() /
            ("lobe-selection-" + std::to_string(::getpid()) + ".lbtf");
    const Btf btf = synth::generate({"default", 4, 4, 1}, Sampling::ubo2003());
    for (float v : btf.data()) inputMax_ = std::max(inputMax_, double(std::abs(v)));
    store_ = io::writeStore(btf, path_.string());
    base_.maxRounds = 1;
    base_.jointIterations = 40;
    base_.lmIterations = 5;
  }
  void TearDown() override { std::filesystem::remove(path_); }
  std::filesystem::path path_;
  TexelStore store_;
  FitSettings base_;
  double inputMax_ = 0.0;
  CpuGradientBackend backend_;
};

TEST_F(ModelSelection, PicksTheCheapestTriedConfigurationThatMeetsTheTarget) {
  SelectionLimits limits;
  limits.maxLobes = 16;
  const double target = 12.0;
  const ModelChoice c = chooseModel(store_, target, base_, limits, backend_, inputMax_);
  ASSERT_TRUE(c.meetsTarget);
  EXPECT_LE(c.trialSeRatioPercent, limits.margin * target);
  const int chosen =
      storedNumbers(c.settings.lobes, c.settings.variates, c.settings.parameterization);
  for (const SelectionTrial& t : c.trials) {
    EXPECT_EQ(t.meets, t.seRatioPercent <= limits.margin * target);
    // Every cheaper configuration that was tried failed the target.
    if (storedNumbers(t.lobes, t.variates, t.parameterization) < chosen) {
      EXPECT_FALSE(t.meets);
    }
  }
  // The search ran more than the first guess.
  EXPECT_GE(c.trials.size(), 2u);
  std::printf("chose J = %d, Np = %d, %s (trial SE %.3f %%) after %zu trials\n", c.settings.lobes,
              c.settings.variates, toString(c.settings.parameterization).c_str(),
              c.trialSeRatioPercent, c.trials.size());
}

TEST_F(ModelSelection, SaysWhenTheLimitsCannotMeetTheTarget) {
  SelectionLimits limits;
  limits.maxLobes = 2;
  limits.maxVariates = 3;
  const ModelChoice c = chooseModel(store_, 1e-6, base_, limits, backend_, inputMax_);
  EXPECT_FALSE(c.meetsTarget);
  ASSERT_FALSE(c.trials.empty());
  double best = 1e9;
  for (const SelectionTrial& t : c.trials) {
    EXPECT_LE(t.lobes, 2);
    best = std::min(best, t.seRatioPercent);
  }
  EXPECT_EQ(c.trialSeRatioPercent, best);  // the best configuration tried is returned
  EXPECT_GT(c.trialSeRatioPercent, 1e-6);
}

TEST(ModelSelectionCount, StoredNumbersLeaveFixedAlphasOut) {
  EXPECT_EQ(storedNumbers(8, 3, Parameterization::Optimized), 102);  // docs/MODEL.md
  EXPECT_EQ(storedNumbers(8, 3, Parameterization::Fixed), 96);
  EXPECT_EQ(storedNumbers(1, 1, Parameterization::Optimized), 3 + 2 + 1 + 2);
}

TEST_F(ModelSelection, RejectsBadTargets) {
  EXPECT_THROW(chooseModel(store_, 0.0, base_, {}, backend_, inputMax_), InputError);
  EXPECT_THROW(chooseModel(store_, -1.0, base_, {}, backend_, inputMax_), InputError);
}

}  // namespace
}  // namespace lobe
