// The typed result event (rheo/result_event.hpp): the decoding of docs/worker-protocol.md's
// example, the errors with their JSON pointers, and the classification vocabulary.
#include <gtest/gtest.h>

#include "rheo/result_event.hpp"

using namespace rheo;
using nlohmann::json;

namespace {

json example() {
  // docs/worker-protocol.md, "result".
  return json::parse(R"({"v":1,"event":"result","job_id":"ab12","status":"done","reason":"",
    "converged":true,"stop":"converged","stop_reason":"","analysis_version":2,"steps":136700,
    "time":2734.0,"strain":6.9,"transient_found":true,"transient_steps":55400,
    "steady_samples":812,"blocks":16,"block_samples":50.7,"tau_int":11.8,"decorrelated":true,
    "targets_met":true,"stationary":true,"precision_unmet":"","not_stationary":"",
    "shear_rate_window":2.0,"mean_diameter":1.0003,"wall_s":75.2,"series_file":"series.csv",
    "stats":{"mu":{"mean":0.2397,"var":0.0011,"err":0.0009,"n":812,"n_eff":96,"tau_int":11.8,
             "plateau":true},"phi":null}})");
}

std::string error_of(const json& body) {
  try {
    decode_result_event(body);
  } catch (const ResultEventError& e) {
    return e.what();
  }
  return "(decoded)";
}

}  // namespace

TEST(ResultEvent, DecodesTheDocumentedExample) {
  const ResultEvent r = decode_result_event(example());
  EXPECT_EQ(r.job_id, "ab12");
  EXPECT_EQ(r.status, Classification::done);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.steps, 136700);
  EXPECT_EQ(r.time, 2734.0);
  EXPECT_EQ(r.analysis_version, 2);
  EXPECT_EQ(r.transient_steps, 55400);
  EXPECT_EQ(r.blocks, 16);
  EXPECT_EQ(r.decorrelated, true);
  EXPECT_EQ(r.stop, "converged");
  EXPECT_EQ(r.series_file, "series.csv");
  ASSERT_EQ(r.stats.count("mu"), 1u);
  EXPECT_EQ(r.stats.count("phi"), 0u);  // null: no statistics
  EXPECT_EQ(r.stats.at("mu").mean, 0.2397);
  EXPECT_EQ(r.stats.at("mu").n, 812);
  EXPECT_EQ(r.stats.at("mu").plateau, true);
  EXPECT_EQ(r.raw, example());
}

TEST(ResultEvent, AnOlderEventWithFewerFieldsDecodes) {
  const ResultEvent r = decode_result_event({{"status", "arrested"},
                                             {"converged", false},
                                             {"steps", 5000},
                                             {"stats", json::object()},
                                             {"message", "shear rate below threshold"}});
  EXPECT_EQ(r.status, Classification::arrested);
  EXPECT_EQ(r.reason, "shear rate below threshold");
  EXPECT_EQ(r.analysis_version, std::nullopt);
  EXPECT_EQ(r.strain, std::nullopt);
  EXPECT_EQ(r.series_file, "series.csv");
}

TEST(ResultEvent, ErrorsNameTheField) {
  json e = example();
  e.erase("steps");
  EXPECT_EQ(error_of(e), ": missing field 'steps'");
  e = example();
  e["status"] = "running";
  EXPECT_NE(error_of(e).find("/status: 'running' is not a result"), std::string::npos);
  e = example();
  e["converged"] = "yes";
  EXPECT_EQ(error_of(e), "/converged: expected true or false");
  e = example();
  e["stats"]["mu"]["mean"] = "high";
  EXPECT_EQ(error_of(e), "/stats/mu/mean: expected a number");
  e = example();
  e["steps"] = 1.5;
  EXPECT_EQ(error_of(e), "/steps: expected an integer");
  EXPECT_EQ(error_of(json::array()), ": the result is not a JSON object");
}

TEST(ResultEvent, ClassificationsAreJobStatusesByName) {
  for (const Classification c :
       {Classification::done, Classification::arrested, Classification::non_simple_shear,
        Classification::box_guard, Classification::not_steady, Classification::failed}) {
    EXPECT_EQ(to_string(c), job_status_name(job_status_of(c)));
    EXPECT_EQ(parse_classification(to_string(c)), c);
  }
  EXPECT_EQ(parse_classification("pending"), std::nullopt);
  EXPECT_EQ(parse_classification("steady"), std::nullopt);
  EXPECT_TRUE(is_result_status(job_status_of(Classification::not_steady)));
  EXPECT_FALSE(is_result_status(job_status_of(Classification::failed)));
}

TEST(ResultEvent, EncodingIsByteCompatibleWithTheWireFormat) {
  // A result as the worker writes it (every field, doubles where it writes doubles): decoding
  // and encoding it again gives the same bytes.
  const json wire = json::parse(R"({"job_id":"ab12","status":"not_steady","reason":"r",
    "converged":false,"stop":"max_steps","stop_reason":"","analysis_version":2,"steps":136700,
    "time":2734.5,"strain":6.9,"transient_found":false,"transient_steps":0,
    "steady_samples":812,"blocks":16,"block_samples":50.7,"tau_int":null,"decorrelated":true,
    "targets_met":false,"stationary":false,"precision_unmet":"mu","not_stationary":"drift",
    "shear_rate_window":2.0,"mean_diameter":1.0003,"wall_s":75.2,"series_file":"series.csv",
    "disturbances":[{"step":403500,"row":806,"ke_ratio":74.8,"phi_drop":0.0275}],
    "stats":{"mu":{"mean":0.2397,"var":0.0011,"err":null,"n":812,"n_eff":96.5,"tau_int":11.8,
             "plateau":false}}})");
  EXPECT_EQ(encode_result_event(decode_result_event(wire)).dump(), wire.dump());
}
