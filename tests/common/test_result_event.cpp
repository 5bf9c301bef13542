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
  EXPECT_EQ(error_of(e), "/converged: expected true or false, found \"yes\"");
  e = example();
  e["stats"]["mu"]["mean"] = "high";
  EXPECT_EQ(error_of(e), "/stats/mu/mean: expected a number, found \"high\"");
  e = example();
  e["steps"] = 1.5;
  EXPECT_EQ(error_of(e), "/steps: expected an integer, found 1.5");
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

TEST(ResultEvent, AnIsotropicResultCarriesItsJammingVerdict) {
  // The keys of an isotropic result (docs/worker-protocol.md): kind and jamming besides the
  // shear result's; encoding the decoded event gives the same bytes.
  ResultEvent isotropic = decode_result_event(example());
  isotropic.jamming = JammingVerdict{1e-9, std::nullopt, 2e-5, JammingCriteria{}};
  const json wire = encode_result_event(isotropic);
  EXPECT_EQ(wire.at("kind"), "isotropic");
  EXPECT_EQ(wire.at("jamming").at("rate"), nullptr);
  EXPECT_EQ(wire.at("jamming").at("criteria"), to_json(JammingCriteria{}));
  const ResultEvent decoded = decode_result_event(wire);
  EXPECT_EQ(decoded.jamming, isotropic.jamming);
  EXPECT_EQ(encode_result_event(decoded).dump(), wire.dump());
  // The fields without a null in the protocol are left out when unknown (no blocks in an
  // isotropic run).
  isotropic.blocks.reset();
  isotropic.time.reset();
  EXPECT_FALSE(encode_result_event(isotropic).contains("blocks"));
  EXPECT_FALSE(encode_result_event(isotropic).contains("time"));
  // A shear result has neither key.
  EXPECT_FALSE(decode_result_event(example()).jamming);
  EXPECT_FALSE(encode_result_event(decode_result_event(example())).contains("kind"));
}

TEST(ResultEvent, AKindOrJammingVerdictThatIsNotOneIsRefused) {
  json e = example();
  e["kind"] = "shear";
  EXPECT_FALSE(decode_result_event(e).jamming);
  e["kind"] = "oscillatory";
  EXPECT_EQ(error_of(e), "/kind: expected \"shear\" or \"isotropic\", found \"oscillatory\"");
  e["kind"] = "isotropic";
  EXPECT_EQ(error_of(e),
            "/jamming: expected an object (the result's kind is \"isotropic\"), found "
            "\"(missing)\"");
  e["jamming"] = {{"ke_ratio", "low"}};
  EXPECT_EQ(error_of(e), "/jamming/ke_ratio: expected a number, found \"low\"");
  e["jamming"] = {{"ke_ratio", 1e-9}, {"criteria", {{"ke_ratio", 1e-8}, {"rate", 1e-4}}}};
  EXPECT_EQ(error_of(e), "/jamming/criteria/pressure_tol: expected a number, found \"(missing)\"");
}

TEST(ResultEvent, CountsAreJsonIntegersAndTheSeriesFileAString) {
  json e = example();
  e["steps"] = 136700.0;  // integral, but not a JSON integer: no worker writes one
  EXPECT_EQ(error_of(e), "/steps: expected an integer, found 136700.0");
  e = example();
  e["stats"]["mu"]["n"] = 812.0;
  EXPECT_EQ(error_of(e), "/stats/mu/n: expected an integer, found 812.0");
  e = example();
  e["transient_steps"] = "many";
  EXPECT_EQ(error_of(e), "/transient_steps: expected an integer, found \"many\"");
  e = example();
  e["series_file"] = 5;
  EXPECT_EQ(error_of(e), "/series_file: expected a file name, found 5");
  e = example();
  e["series_file"] = "";
  EXPECT_EQ(decode_result_event(e).series_file, "");  // kept: the result check refuses it
  e = example();
  e["blocks"] = 16.0;  // analysis counts of older records: integral floats are taken
  EXPECT_EQ(decode_result_event(e).blocks, 16);
}
