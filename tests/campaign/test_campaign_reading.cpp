// Reading a campaign file and its text (campaign_reading.cpp): only bounded regular files,
// syntax errors as line:column, keys given twice.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "rheo/campaign.hpp"

namespace fs = std::filesystem;

namespace {

/// The CampaignError F throws (a test failure when it throws none).
template <class F>
rheo::CampaignError error_of(F&& f) {
  try {
    f();
  } catch (const rheo::CampaignError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted";
  return rheo::CampaignError("", {});
}

class ScratchDir {
 public:
  ScratchDir()
      : path_(fs::temp_directory_path() / ("campaign_reading_" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~ScratchDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

}  // namespace

TEST(CampaignReading, OnlyARegularFileIsRead) {
  const ScratchDir dir;
  const auto as_dir = error_of([&] { (void)rheo::load_campaign(dir.path()); });
  ASSERT_EQ(as_dir.issues().size(), 1U);
  EXPECT_EQ(as_dir.issues()[0].message, "is a directory; expected a campaign JSON file");
  EXPECT_EQ(as_dir.file(), dir.path().string());

  const fs::path fifo = dir.path() / "fifo.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto as_fifo = error_of([&] { (void)rheo::load_campaign(fifo); });
  ASSERT_EQ(as_fifo.issues().size(), 1U);
  EXPECT_EQ(as_fifo.issues()[0].message, "is a FIFO; expected a campaign JSON file");
}

TEST(CampaignReading, AFileLargerThanTheLimitIsRefused) {
  const ScratchDir dir;
  const fs::path big = dir.path() / "big.json";
  {
    std::ofstream out(big, std::ios::binary);
    out << std::string(rheo::kMaxCampaignBytes + 1, ' ');
  }
  const auto e = error_of([&] { (void)rheo::load_campaign(big); });
  ASSERT_EQ(e.issues().size(), 1U);
  EXPECT_EQ(e.issues()[0].message,
            "larger than 16 MiB; expected a campaign JSON file (a real one is a few kB)");
}

TEST(CampaignReading, ANumberOutOfRangeIsLocatedAtItsToken) {
  const std::string text = "{\n  \"name\": \"1e400\",\n  \"seed\": 1e400\n}";
  const auto e = error_of([&] { (void)rheo::campaign_from_text(text, "inline.json"); });
  ASSERT_EQ(e.issues().size(), 1U);
  EXPECT_EQ(e.issues()[0].where, "3:11");  // the string "1e400" is not the number
  EXPECT_EQ(e.issues()[0].message,
            "not valid JSON: number 1e400 is out of range; expected a finite number of magnitude "
            "below 1.8e308");
}

TEST(CampaignReading, KeysGivenTwiceAreNamedByTheirPointer) {
  const std::string text = R"({"name": "x", "seed": 1, "states": [
      {"P": 1e-3, "N": 300, "mu_ext": [0.1], "mu_ext": [0.2]}]})";
  const auto e = error_of([&] { (void)rheo::campaign_from_text(text, "inline.json"); });
  ASSERT_EQ(e.issues().size(), 1U);
  EXPECT_EQ(e.issues()[0].where, "/states/0/mu_ext");
  EXPECT_EQ(e.issues()[0].message,
            "duplicate key; expected each key once in an object (only the last value would be "
            "used)");
}
