// `lobe sample --layout`, `lobe info` and `lobe slice` on every input layout
// (docs/CLI.md), and the bad-input contract: one line naming the file, exit code 2,
// no cache file left behind.

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "CliRun.h"
#include "lobe/io/BtfSource.h"
#include "lobe/io/Input.h"

namespace {

namespace fs = std::filesystem;

using lobe::testing::CliResult;

class CliInput : public lobe::testing::CliTest {
 protected:
  std::vector<std::string> cacheFiles() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_ / "cache"))
      names.push_back(e.path().filename());
    return names;
  }
};

std::vector<float> readImage(const std::string& p, int& w, int& h) {
  auto in = OIIO::ImageInput::open(p);
  EXPECT_TRUE(in) << p;
  if (!in) return {};
  w = in->spec().width;
  h = in->spec().height;
  std::vector<float> px(std::size_t(w) * h * 3);
  in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, px.data());
  return px;
}

TEST_F(CliInput, EveryLayoutIsDetectedAndDescribed) {
  struct Case {
    std::string layout, image, format, target;
  };
  const std::vector<Case> cases = {
      {"ubo2003", "jpg", "ubo2003", "u"}, {"ubo2003", "png", "ubo2003", "up"},
      {"utia", "png", "utia", "t"},       {"utia", "exr", "utia", "te"},
      {"atrium", "hdr", "atrium", "a"},   {"btf", "", "ubo2014-dfmf", "b.btf"},
      {"native", "", "native", "n.lbtf"}};
  for (const Case& c : cases) {
    const std::string target = path(c.target);
    CliResult r = lobe("sample -o " + target + " --layout " + c.layout + " --size 5" +
                       (c.image.empty() ? "" : " --image " + c.image));
    ASSERT_EQ(r.code, 0) << c.layout << ": " << r.err;
    r = lobe("info " + target + " --json");
    ASSERT_EQ(r.code, 0) << c.layout << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("format"), c.format) << c.layout;
    EXPECT_EQ(j.at("width"), 5);
    EXPECT_EQ(j.at("height"), 5);
    EXPECT_EQ(j.at("views"), 81);
    EXPECT_EQ(j.at("lights"), 81);
    EXPECT_EQ(j.at("pairs"), 6561);
    EXPECT_EQ(j.at("channels"), 3);
    EXPECT_GT(j.at("max").get<double>(), 0.0);
    EXPECT_EQ(j.at("bytes"), 5 * 5 * 6561 * 3 * 2);
  }
}

TEST_F(CliInput, SliceOfABtfMatchesTheExactDecode) {
  const std::string btf = path("s.btf");
  ASSERT_EQ(lobe("sample -o " + btf + " --layout btf --size 6 --components 16").code, 0);
  const auto source = lobe::io::openInput(btf);
  const lobe::Sampling& S = source->sampling();
  for (int k : {0, 100, 3000, 6560}) {
    const auto& l = S.light(k);
    const auto& v = S.view(k);
    const std::string img = path("slice" + std::to_string(k) + ".exr");
    char light[64], view[64];
    std::snprintf(light, sizeof light, "%.6f,%.6f", l.thetaDeg, l.phiDeg);
    std::snprintf(view, sizeof view, "%.6f,%.6f", v.thetaDeg, v.phiDeg);
    const CliResult r =
        lobe("slice " + btf + " --light " + light + " --view " + view + " -o " + img);
    ASSERT_EQ(r.code, 0) << r.err;
    int w = 0, h = 0;
    const std::vector<float> got = readImage(img, w, h);
    ASSERT_EQ(w, 6);
    ASSERT_EQ(h, 6);
    std::vector<float> want(std::size_t(w) * h * 3);
    source->readPair(k, want.data());
    for (std::size_t i = 0; i < want.size(); ++i)
      EXPECT_NEAR(got[i], want[i], std::abs(want[i]) * 1e-3 + 1e-7)
          << "pair " << k << " value " << i;
  }
  // The PNG slice is the sRGB encoding of the same image.
  ASSERT_EQ(lobe("slice " + btf + " --light 0,0 --view 0,0 -o " + path("s.png")).code, 0);
  int w = 0, h = 0;
  EXPECT_EQ(readImage(path("s.png"), w, h).size(), 6u * 6u * 3u);
}

TEST_F(CliInput, UnmeasuredPairNamesTheNearest) {
  ASSERT_EQ(lobe("sample -o " + path("f") + " --layout ubo2003 --image png --size 2").code, 0);
  const CliResult r = lobe("slice " + path("f") + " --light 31,2 --view 45,20 -o " + path("x.png"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nearest is light 30,0 view 45,20"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(lobe("slice " + path("f") + " --light 91,0 --view 0,0 -o " + path("x.png")).code, 2);
}

TEST_F(CliInput, BadInputsExitTwoWithOneLineAndLeaveNoCache) {
  const std::string btf = path("t.btf");
  ASSERT_EQ(lobe("sample -o " + btf + " --layout btf --size 3 --components 4").code, 0);
  const auto size = fs::file_size(btf);
  // Truncations at a spread of offsets (the reader's own test covers every byte).
  for (std::uintmax_t cut :
       {std::uintmax_t(0), std::uintmax_t(5), std::uintmax_t(64), size / 3, size / 2, size - 1}) {
    const std::string t = path("cut.btf");
    fs::copy_file(btf, t, fs::copy_options::overwrite_existing);
    fs::resize_file(t, cut);
    for (const std::string& cmd : {"info " + t, "fit " + t + " -o " + path("x.lobe")}) {
      const CliResult r = lobe(cmd);
      EXPECT_EQ(r.code, 2) << cmd << " cut at " << cut << ": " << r.err;
      EXPECT_EQ(r.err.find("lobe: " + t), 0u) << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
  }
  EXPECT_TRUE(cacheFiles().empty());

  // A folder with a missing image; an empty folder.
  ASSERT_EQ(lobe("sample -o " + path("m") + " --layout utia --size 2").code, 0);
  fs::remove(path("m/tv000_pv000/tl000_pl000_tv000_pv000.png"));
  CliResult r = lobe("info " + path("m"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("tl000_pl000_tv000_pv000.png"), std::string::npos) << r.err;
  fs::create_directories(path("empty"));
  r = lobe("info " + path("empty"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(path("empty")), std::string::npos) << r.err;
  EXPECT_TRUE(cacheFiles().empty());
}

TEST_F(CliInput, CacheIsReusedUntilTheInputChanges) {
  ASSERT_EQ(lobe("sample -o " + path("c") + " --layout ubo2003 --image png --size 3").code, 0);
  ASSERT_EQ(lobe("info " + path("c")).code, 0);
  ASSERT_EQ(cacheFiles().size(), 1u);
  const fs::path cache = dir_ / "cache" / cacheFiles()[0];
  const auto first = fs::last_write_time(cache);
  ASSERT_EQ(lobe("info " + path("c")).code, 0);
  EXPECT_EQ(fs::last_write_time(cache), first) << "unchanged input, cache reused";
  // Rewriting the images (new mtimes, another seed) rebuilds it.
  ASSERT_EQ(lobe("sample -o " + path("c") + " --layout ubo2003 --image png --size 3 --seed 9").code,
            0);
  ASSERT_EQ(lobe("info " + path("c")).code, 0);
  EXPECT_NE(fs::last_write_time(cache), first);
}

}  // namespace
