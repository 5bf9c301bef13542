// Malformed campaigns: each file under data/bad/ must be refused with the issue listed here
// (JSON pointer or line:column, and a fragment of the message), and nothing else must slip
// through as a partially valid campaign.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rheo/campaign.hpp"

namespace {

const std::filesystem::path kBad = std::filesystem::path(RHEO_CAMPAIGN_TEST_DATA) / "bad";

struct BadCase {
  const char* file;     ///< under data/bad/, without ".json"
  const char* where;    ///< expected JSON pointer or line:column
  const char* message;  ///< expected fragment of the message
  std::size_t issues;   ///< expected number of issues in all
};

std::ostream& operator<<(std::ostream& out, const BadCase& c) {
  return out << c.file;
}

const BadCase kCases[] = {
    {"syntax_missing_comma", "4:10", "not valid JSON: syntax error while parsing object", 1},
    {"syntax_trailing_comma", "5:47", "not valid JSON: syntax error while parsing value", 1},
    {"syntax_truncated", "4:14", "not valid JSON", 1},
    {"not_an_object", "", "expected object, found array", 1},
    {"missing_name", "/name", "missing required property (expected string)", 1},
    {"seed_string", "/seed", "expected integer, found string \"42\"", 1},
    {"seed_fraction", "/seed", "expected integer, found number 1.5", 1},
    {"name_with_space", "/name", "expected a string matching ^[A-Za-z0-9]", 1},
    {"pressure_zero", "/states/0/P", "must be > 0, found 0", 1},
    {"pressure_negative", "/states/1/P", "must be > 0, found -0.001", 1},
    {"size_one", "/states/0/N", "must be >= 2, found 1", 1},
    {"size_fraction", "/states/1/N", "must be a whole number, found 1000.5", 1},
    {"mu_negative", "/states/0/mu_ext/1", "must be >= 0, found -0.1", 1},
    {"mu_empty", "/states/0/mu_ext", "must have at least 1 element(s), found []", 1},
    {"mu_duplicate", "/states/0/mu_ext/2", "duplicate value 0.2 (same as element 1)", 1},
    {"mu_not_list", "/states/0/mu_ext", "expected array or object, found string", 1},
    {"mu_range_backwards", "/states/0/mu_ext/to", "must be > from (0.3), found 0.1", 1},
    {"mu_range_bad_spacing", "/states/0/mu_ext/spacing",
     "expected one of [\"linear\",\"log\"], found \"quadratic\"", 1},
    {"mu_range_log_from_zero", "/states/0/mu_ext/from",
     "must be > 0 for \"spacing\": \"log\", found 0", 1},
    {"unknown_top_level_key", "/sweeps", "unknown property; expected one of: $schema, backend", 1},
    {"unknown_protocol_key", "/protocol/damping",
     "unknown property; expected one of: Pdamp, d_max, d_min, drag, dt, gamma_n", 1},
    {"unknown_state_run_key", "/states/1/run/max_step",
     "unknown property; did you mean \"max_steps\"? expected one of: arrest_min_phi", 1},
    {"unknown_state_key", "/states/0/pressure",
     "unknown property; expected one of: I_convention, I_target, I_tolerance, N, P, "
     "arrest_boundary, isotropic, max_probes, mpi_ranks, mu_ext, protocol, run",
     1},
    {"missing_state_mu_ext", "/states/1",
     "missing: a state needs \"mu_ext\", \"I_target\", \"arrest_boundary\" or "
     "\"isotropic\"",
     1},
    {"min_steps_above_max_steps", "/run/min_steps",
     "must be <= max_steps (100000, set at /run/max_steps), found 200000", 1},
    {"state_max_steps_below_min_steps", "/states/1/run/max_steps",
     "must be >= min_steps (10000, set at /run/min_steps), found 5000", 1},
    {"sample_interval_above_max_steps", "/states/0/run/sample_interval",
     "must be <= max_steps (100000, set at /run/max_steps), found 200000", 1},
    {"steps_fraction", "/run/max_steps", "must be a whole number, found 100000.5", 1},
    {"d_min_above_d_max", "/protocol/d_min", "must be <= d_max (1.1, default), found 1.2", 1},
    {"realizations_zero", "/realizations", "must be >= 1, found 0", 1},
    {"mpi_ranks_zero", "/states/0/mpi_ranks", "must be >= 1, found 0", 1},
    {"duplicate_state", "/states/2", "duplicate state P=0.001, N=300 (first at /states/0)", 1},
    {"duplicate_state_in_grid", "/grid", "duplicate state P=0.01, N=1000 (first at /states/1)", 1},
    {"grid_pressures_not_list", "/grid/P", "expected array, found number 0.0001", 1},
    // Only the real mistake: the override is not blamed for matching no (unreadable) state.
    {"states_not_list", "/states", "expected array, found object {\"N\":300", 1},
    {"duplicate_key", "/states/1/mu_ext", "duplicate key; expected each key once", 1},
    {"no_states", "/states", "missing: a campaign needs \"states\" or \"grid\"", 1},
    {"override_matches_nothing", "/overrides/0/where",
     "matches no state of the campaign, found {\"P\":1e-05}", 1},
    {"override_without_where", "/overrides/0/where", "missing required property (expected object)",
     1},
    {"backend_partition_number", "/backend/slurm/partition", "expected string, found integer 5", 1},
    {"backend_unknown_kind", "/backend/kubernetes",
     "unknown property; expected one of: local, slurm", 1},
    {"backend_time_limit_format", "/backend/slurm/size_classes/0/time_limit",
     "expected a string matching ^([0-9]+-)?[0-9]{1,3}:[0-5][0-9]:[0-5][0-9]$, found \"5h\"", 1},
    {"backend_size_classes_unordered", "/backend/slurm/size_classes/1/max_N",
     "must be > max_N of the previous class (3000), found 1000", 1},
    {"backend_ranks_above_cores", "/backend/slurm/size_classes/0/mpi_ranks",
     "must be <= cores (2), found 4", 1},
    {"state_larger_than_size_classes", "/states/1/N",
     "must be <= the largest Slurm size class max_N (500 in /backend/slurm/size_classes), found "
     "1000",
     1},
    {"isotropic_zero", "/states/0/isotropic", "must be >= 1, found 0", 1},
    {"isotropic_string", "/states/1/isotropic", "found string", 1},
    {"isotropic_run_unknown_key", "/states/0/isotropic/run/max_step", "did you mean \"max_steps\"?",
     1},
    {"isotropic_run_steps_backwards", "/states/0/isotropic/run/min_steps",
     "must be <= max_steps (5000), found 10000", 1},
    {"jamming_ke_ratio_zero", "/run/jamming/ke_ratio", "must be > 0, found 0", 1},
    {"backend_lead_beyond_time_limit", "/backend/slurm/checkpoint_signal_lead_s",
     "must be shorter than size_classes/0/time_limit (00:05:00), found 600 s", 1},
    {"local_timeout_negative", "/backend/local/job_timeout_s", "must be > 0, found -5", 1},
    // Every issue of a file is reported, not only the first.
    {"many_issues", "/states/1/mu_ext", "must have at least 1 element(s)", 5},
};

class MalformedCampaign : public testing::TestWithParam<BadCase> {};

TEST_P(MalformedCampaign, IsRefusedWithTheExpectedIssue) {
  const BadCase& c = GetParam();
  const auto file = kBad / (std::string(c.file) + ".json");
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  try {
    (void)rheo::load_campaign(file);
    FAIL() << file << " was accepted";
  } catch (const rheo::CampaignError& e) {
    EXPECT_EQ(e.file(), file.string());
    std::string all;
    bool found = false;
    for (const auto& issue : e.issues()) {
      all += "  " + issue.where + ": " + issue.message + "\n";
      if (issue.where == c.where && issue.message.find(c.message) != std::string::npos) {
        found = true;
      }
    }
    EXPECT_TRUE(found) << "expected " << c.where << ": " << c.message << "\ngot:\n" << all;
    EXPECT_EQ(e.issues().size(), c.issues) << all;
    // what() names the file first on every line.
    const std::string what = e.what();
    const std::string expected_line =
        file.string() + ": " + (std::string(c.where).empty() ? "" : std::string(c.where) + ": ");
    EXPECT_NE(what.find(expected_line), std::string::npos) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(BadFiles, MalformedCampaign, testing::ValuesIn(kCases),
                         [](const testing::TestParamInfo<BadCase>& param) {
                           return std::string(param.param.file);
                         });

TEST(MalformedCampaignFiles, EveryBadFileHasAnExpectation) {
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kBad)) {
    const std::string stem = entry.path().stem().string();
    ++files;
    const bool listed = std::any_of(std::begin(kCases), std::end(kCases),
                                    [&](const BadCase& c) { return stem == c.file; });
    EXPECT_TRUE(listed) << entry.path() << " has no expected error in kCases";
  }
  EXPECT_GE(files, 20U);
}

TEST(MalformedCampaignFiles, ManyIssuesAreAllListed) {
  try {
    (void)rheo::load_campaign(kBad / "many_issues.json");
    FAIL() << "accepted";
  } catch (const rheo::CampaignError& e) {
    std::vector<std::string> where;
    for (const auto& issue : e.issues()) where.push_back(issue.where);
    const std::vector<std::string> expected = {"/colour", "/name", "/seed", "/states/0/P",
                                               "/states/1/mu_ext"};
    EXPECT_EQ(where, expected) << e.what();
    // what(): one "FILE: WHERE: MESSAGE" line per issue, in the same order.
    std::istringstream lines(e.what());
    std::string line;
    std::size_t count = 0;
    while (std::getline(lines, line)) {
      ASSERT_LT(count, expected.size());
      EXPECT_EQ(line.rfind(e.file() + ": " + expected[count] + ": ", 0), 0U) << line;
      ++count;
    }
    EXPECT_EQ(count, expected.size());
  }
}

TEST(MalformedCampaignFiles, MissingFileNamesTheFile) {
  const auto file = kBad / "does_not_exist.json";
  try {
    (void)rheo::load_campaign(file);
    FAIL() << "accepted";
  } catch (const rheo::CampaignError& e) {
    ASSERT_EQ(e.issues().size(), 1U);
    EXPECT_NE(e.issues()[0].message.find("cannot open for reading"), std::string::npos);
    EXPECT_EQ(std::string(e.what()).rfind(file.string() + ": cannot open", 0), 0U) << e.what();
  }
}

TEST(CampaignSyntax, LineAndColumnAgreeWithTheParser) {
  // nlohmann's own message carries "line L, column C"; ours must name the same place.
  const std::string text = "{\n  \"name\": \"x\",\n  \"seed\": 1,,\n}";
  try {
    (void)rheo::campaign_from_text(text, "inline.json");
    FAIL() << "accepted";
  } catch (const rheo::CampaignError& e) {
    ASSERT_EQ(e.issues().size(), 1U);
    EXPECT_EQ(e.issues()[0].where, "3:13");
    EXPECT_EQ(e.file(), "inline.json");
  }
}

TEST(CampaignSemantics, DuplicateValuesWrittenDifferentlyAreCaught) {
  // 0.2 and 2e-1 are the same number; the schema compares JSON values, expansion compares
  // numbers.
  const auto doc = nlohmann::json::parse(
      R"({"name": "x", "seed": 1, "states": [{"P": 1e-3, "N": 300, "mu_ext": [0.2, 2e-1]}]})");
  try {
    (void)rheo::campaign_from_json(doc, "inline");
    FAIL() << "accepted";
  } catch (const rheo::CampaignError& e) {
    ASSERT_FALSE(e.issues().empty());
    EXPECT_EQ(e.issues()[0].where, "/states/0/mu_ext/1") << e.what();
  }
}

TEST(CampaignSemantics, RangeCollidingAfterRoundingIsRefused) {
  const auto doc = nlohmann::json::parse(R"({"name": "x", "seed": 1, "states": [
      {"P": 1e-3, "N": 300, "mu_ext": {"from": 0.1, "to": 0.1000001, "count": 5}}]})");
  try {
    (void)rheo::campaign_from_json(doc, "inline");
    FAIL() << "accepted";
  } catch (const rheo::CampaignError& e) {
    ASSERT_EQ(e.issues().size(), 1U) << e.what();
    EXPECT_EQ(e.issues()[0].where, "/states/0/mu_ext");
    EXPECT_NE(e.issues()[0].message.find("after rounding"), std::string::npos) << e.what();
  }
}

}  // namespace

namespace {

// Every value of a valid campaign replaced by values of other types and out-of-range numbers:
// the loader must either accept the result or throw CampaignError with at least one issue
// that points into the document, never another exception and never a crash.
void collect_pointers(const nlohmann::json& value, const std::string& pointer,
                      std::vector<std::string>& out) {
  out.push_back(pointer);
  if (value.is_object()) {
    for (const auto& [key, child] : value.items())
      collect_pointers(child, pointer + "/" + key, out);
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) {
      collect_pointers(value[i], pointer + "/" + std::to_string(i), out);
    }
  }
}

TEST(MalformedCampaignFiles, AnyValueReplacedGivesIssuesNotCrashes) {
  std::ifstream in(std::filesystem::path(RHEO_CAMPAIGN_TEST_DATA) / "good" / "layered.json");
  const auto good = nlohmann::json::parse(in);
  std::vector<std::string> pointers;
  collect_pointers(good, "", pointers);
  const std::vector<nlohmann::json> replacements = {
      nullptr, "text", -1, 0, 1.5, 1e300, nlohmann::json::array(), nlohmann::json::object(), true};
  std::size_t refused = 0;
  for (const auto& pointer : pointers) {
    if (pointer.empty() || pointer == "/$schema" || pointer == "/description") continue;
    for (const auto& replacement : replacements) {
      auto doc = good;
      doc[nlohmann::json::json_pointer(pointer)] = replacement;
      try {
        (void)rheo::campaign_from_json(doc, "mutated");
      } catch (const rheo::CampaignError& e) {
        ++refused;
        ASSERT_FALSE(e.issues().empty()) << pointer << " = " << replacement.dump();
        for (const auto& issue : e.issues()) {
          EXPECT_FALSE(issue.message.empty()) << pointer;
          EXPECT_TRUE(issue.where.empty() || issue.where.front() == '/') << issue.where;
        }
      } catch (const std::exception& e) {
        ADD_FAILURE() << pointer << " = " << replacement.dump() << ": " << e.what();
      }
    }
  }
  EXPECT_GT(refused, pointers.size());
}

}  // namespace
