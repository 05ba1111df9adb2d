#pragma once
// A folder of its own for each test: temp/lobe-test-PID-SUITE-NAME, empty before
// the test and removed after it. With OwnCache::Yes the texel-store cache of the
// test process and of the `lobe` processes it starts (LOBE_CACHE_DIR) is the
// folder's cache/, so that tests never share or leave caches.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace lobe::testing {

enum class OwnCache { No, Yes };

template <OwnCache cache = OwnCache::No>
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ =
        std::filesystem::temp_directory_path() / ("lobe-test-" + std::to_string(::getpid()) + "-" +
                                                  test->test_suite_name() + "-" + test->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    if (cache == OwnCache::Yes) {
      std::filesystem::create_directories(dir_ / "cache");
      ::setenv("LOBE_CACHE_DIR", (dir_ / "cache").c_str(), 1);
    }
  }
  void TearDown() override {
    if (cache == OwnCache::Yes) ::unsetenv("LOBE_CACHE_DIR");
    std::filesystem::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string dir() const { return dir_.string(); }

  std::filesystem::path dir_;
};

}  // namespace lobe::testing
