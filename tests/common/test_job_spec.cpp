#include <gtest/gtest.h>

#include "rheo/job_spec.hpp"

using namespace rheo;
using nlohmann::json;

namespace {
json minimal() {
  return {{"schema", "rheosweep.job/1"}, {"N", 300}, {"P", 1e-3}, {"mu_ext", 0.3}, {"seed", 42},
          {"job_dir", "/tmp/x"}};
}
std::string pointer_of(const json& doc) {
  try {
    job_spec_from_json(doc);
  } catch (const SpecError& e) {
    return e.pointer();
  }
  return "<no error>";
}
}  // namespace

TEST(JobSpec, DefaultsAreThePapers) {
  auto spec = job_spec_from_json(minimal());
  EXPECT_EQ(spec.N, 300);
  EXPECT_DOUBLE_EQ(spec.protocol.Pdamp, 0.2256);
  EXPECT_DOUBLE_EQ(spec.protocol.dt, 0.02);
  EXPECT_DOUBLE_EQ(spec.protocol.drag, 0.05);
  EXPECT_DOUBLE_EQ(spec.protocol.rho_p, 1.91);
  EXPECT_DOUBLE_EQ(spec.run.arrest_shear_rate, 1e-9);
  EXPECT_DOUBLE_EQ(spec.run.beta_threshold, 0.95);
}

TEST(JobSpec, RoundTripsThroughJson) {
  auto doc = minimal();
  doc["protocol"] = {{"ptemp", 2.0}};
  doc["run"] = {{"max_steps", 50000}, {"steady", {{"plateau_levels", 4}}}};
  auto spec = job_spec_from_json(doc);
  auto again = job_spec_from_json(to_json(spec));
  EXPECT_EQ(again.protocol, spec.protocol);
  EXPECT_EQ(again.run, spec.run);
  EXPECT_DOUBLE_EQ(again.protocol.ptemp, 2.0);
  EXPECT_EQ(again.run.steady.plateau_levels, 4);
}

TEST(JobSpec, BadFieldsAreNamed) {
  auto d = minimal();
  d.erase("P");
  EXPECT_EQ(pointer_of(d), "");  // required property missing is reported at the object
  d = minimal();
  d["P"] = 0.0;
  EXPECT_EQ(pointer_of(d), "/P");
  d = minimal();
  d["N"] = 1;
  EXPECT_EQ(pointer_of(d), "/N");
  d = minimal();
  d["N"] = "300";
  EXPECT_EQ(pointer_of(d), "/N");
  d = minimal();
  d["mu_ext"] = -0.1;
  EXPECT_EQ(pointer_of(d), "/mu_ext");
  d = minimal();
  d["protocol"] = {{"dtt", 0.01}};
  EXPECT_EQ(pointer_of(d), "/protocol");
  d = minimal();
  d["run"] = {{"min_steps", 10}, {"max_steps", 5}};
  EXPECT_EQ(pointer_of(d), "/run/min_steps");
  d = minimal();
  d["protocol"] = {{"d_min", 1.2}};
  EXPECT_EQ(pointer_of(d), "/protocol/d_min");
}

TEST(JobSpec, MissingFieldMessageNamesIt) {
  auto d = minimal();
  d.erase("mu_ext");
  try {
    job_spec_from_json(d);
    FAIL();
  } catch (const SpecError& e) {
    EXPECT_NE(std::string(e.what()).find("mu_ext"), std::string::npos) << e.what();
  }
}
