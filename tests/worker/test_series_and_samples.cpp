#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "rheo/worker/lammps_input.hpp"
#include "rheo/worker/run_monitor.hpp"
#include "rheo/worker/sample.hpp"
#include "rheo/worker/series_file.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("rheo_worker_test_" + std::to_string(::getpid()) + name);
}

SeriesRow row_with(std::int64_t step, double value) {
  SeriesRow r{};
  r.fill(value);
  r[series_column("step")] = static_cast<double>(step);
  return r;
}

TEST(SeriesFile, HeaderIsTheContractColumns) {
  const std::string header = series_header();
  EXPECT_TRUE(header.starts_with("step,time,strain,shear_rate"));
  EXPECT_TRUE(header.ends_with("sigma_yz,D_trace"));
  EXPECT_EQ(std::count(header.begin(), header.end(), ','),
            static_cast<long>(kSeriesColumns.size()) - 1);
}

TEST(SeriesFile, RoundTripsExactlyAndWritesNan) {
  const auto file = temp_file("rt.csv");
  SeriesRow r = row_with(100, 0.1);
  r[series_column("mu")] = 1.0 / 3.0;
  r[series_column("beta")] = std::numeric_limits<double>::quiet_NaN();
  {
    SeriesWriter w = SeriesWriter::create(file);
    w.append(r);
    w.flush();
    EXPECT_EQ(w.rows(), 1);
    EXPECT_EQ(w.bytes(), fs::file_size(file));
  }
  int seen = 0;
  scan_series(file, 0, [&](std::int64_t index, const SeriesRow& got) {
    EXPECT_EQ(index, 0);
    EXPECT_EQ(got[series_column("mu")], 1.0 / 3.0);
    EXPECT_TRUE(std::isnan(got[series_column("beta")]));
    ++seen;
  });
  EXPECT_EQ(seen, 1);
  EXPECT_NE(format_series_row(r).find(",nan,"), std::string::npos);
  fs::remove(file);
}

TEST(SeriesFile, ResumeTruncatesToTheCheckpointedLength) {
  const auto file = temp_file("resume.csv");
  std::uintmax_t bytes = 0;
  {
    SeriesWriter w = SeriesWriter::create(file);
    w.append(row_with(100, 1));
    w.append(row_with(200, 2));
    w.flush();
    bytes = w.bytes();
    w.append(row_with(300, 3));  // written after the checkpoint: must disappear on resume
    w.flush();
  }
  {
    SeriesWriter w = SeriesWriter::resume(file, bytes, 2);
    w.append(row_with(300, 30));
    w.flush();
    EXPECT_EQ(w.rows(), 3);
  }
  std::vector<double> steps, values;
  scan_series(file, 1, [&](std::int64_t, const SeriesRow& r) {
    steps.push_back(r[series_column("step")]);
    values.push_back(r[series_column("mu")]);
  });
  EXPECT_EQ(steps, (std::vector<double>{200, 300}));
  EXPECT_EQ(values, (std::vector<double>{2, 30}));
  EXPECT_THROW(SeriesWriter::resume(file, fs::file_size(file) + 10, 3), std::runtime_error);
  fs::remove(file);
}

/// The message of the std::runtime_error that F throws ("" when it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(SeriesFile, ResumeRejectsAByteCountOffALineBoundaryOrDisagreeingWithTheRows) {
  const auto file = temp_file("resume_check.csv");
  std::uintmax_t after_two = 0;
  std::uintmax_t after_three = 0;
  {
    SeriesWriter w = SeriesWriter::create(file);
    w.append(row_with(100, 1));
    w.append(row_with(200, 2));
    w.flush();
    after_two = w.bytes();
    w.append(row_with(300, 3));
    w.flush();
    after_three = w.bytes();
  }
  const std::string original = [&] {
    std::ifstream in(file);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }();
  auto restore = [&] { std::ofstream(file, std::ios::binary) << original; };

  // Inside a line: the kept prefix would end with half a row.
  std::string message = error_of([&] { SeriesWriter::resume(file, after_two - 5, 2); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("not at a line end"), std::string::npos) << message;
  EXPECT_EQ(fs::file_size(file), after_three) << "a rejected resume must not truncate";

  // A line boundary with another row count than the checkpoint says.
  message = error_of([&] { SeriesWriter::resume(file, after_three, 2); });
  EXPECT_NE(message.find("expected 2 data rows, found 3"), std::string::npos) << message;
  message = error_of([&] { SeriesWriter::resume(file, after_two, 3); });
  EXPECT_NE(message.find("expected 3 data rows, found 2"), std::string::npos) << message;

  // Inside the header.
  message = error_of([&] { SeriesWriter::resume(file, 10, 0); });
  EXPECT_NE(message.find("not at a line end"), std::string::npos) << message;

  // A last kept row after the checkpoint's step.
  message = error_of([&] { SeriesWriter::resume(file, after_two, 2, 150); });
  EXPECT_NE(message.find("step 200"), std::string::npos) << message;
  EXPECT_NE(message.find("150"), std::string::npos) << message;

  // A damaged header.
  {
    std::string damaged = original;
    damaged[0] = 'X';
    std::ofstream(file, std::ios::binary) << damaged;
  }
  message = error_of([&] { SeriesWriter::resume(file, after_two, 2); });
  EXPECT_NE(message.find("header"), std::string::npos) << message;
  restore();

  // The consistent prefix is accepted (and the step bound is inclusive).
  EXPECT_EQ(error_of([&] { SeriesWriter::resume(file, after_two, 2, 200); }), "");
  EXPECT_EQ(fs::file_size(file), after_two);
  restore();
  EXPECT_EQ(error_of([&] { SeriesWriter::resume(file, series_header().size() + 1, 0, 0); }), "");
  fs::remove(file);
}

TEST(SeriesFile, MalformedFilesAreRejectedWithTheLine) {
  const auto file = temp_file("bad.csv");
  {
    std::ofstream out(file);
    out << series_header() << "\n1,2,3\n";
  }
  try {
    scan_series(file, 0, [](std::int64_t, const SeriesRow&) {});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  fs::remove(file);
}

TEST(Sample, SimpleShearCellSequenceThroughFlips) {
  // A cube sheared at constant engineering rate g: xy grows by g * ly * dt per sample and the
  // box flips (xy -> xy - lx) whenever it passes lx/2. Every sample must see the same rate.
  const double g = 1e-3, dt_sample = 2.0, length = 10.0;
  PackingProperties packing{100, 100.0, 1.0, 1.91};
  SampleHistory history{Cell{length, length, length, 0, 0, 0}, 0.0, 0.0};
  double unwrapped_xy = 0;
  for (int i = 1; i <= 600; ++i) {
    unwrapped_xy += g * length * dt_sample;
    double xy = unwrapped_xy - length * std::nearbyint(unwrapped_xy / length);
    RawState raw;
    raw.step = std::int64_t{i} * 100;
    raw.time = i * dt_sample;
    raw.cell = Cell{length, length, length, xy, 0, 0};
    // tension-positive sigma: P = 1e-3, sigma_xy = 0.3 P -> LAMMPS pxy = -3e-4
    raw.pressure = {1e-3, 1e-3, 1e-3, -3e-4, 0, 0};
    raw.contact_sum = 500;
    raw.kinetic_energy = 1.0;
    raw.atoms = 100;
    const SeriesRow row = make_sample(raw, packing, history);
    ASSERT_NEAR(row[series_column("shear_rate")], g, 1e-12) << "sample " << i;
    EXPECT_NEAR(row[series_column("gdot_paper")], g / 2, 1e-12);
    EXPECT_NEAR(row[series_column("mu")], 0.3, 1e-9);
    EXPECT_NEAR(std::fabs(row[series_column("beta")]), 1.0, 1e-9);
    EXPECT_NEAR(row[series_column("pressure")], 1e-3, 1e-15);
    EXPECT_NEAR(row[series_column("Z")], 5.0, 1e-15);
    EXPECT_NEAR(row[series_column("ke")], 0.01, 1e-15);
    EXPECT_NEAR(row[series_column("strain")], g * dt_sample * i, 1e-9);
    EXPECT_NEAR(row[series_column("I")], g * std::sqrt(1.91 / 1e-3), 1e-9);
    EXPECT_NEAR(row[series_column("I_paper")], row[series_column("I")] / 4, 1e-12);
    EXPECT_EQ(row[series_column("xy")], xy);
  }
  EXPECT_GT(unwrapped_xy, 1.0 * length);  // the sequence really went through flips
}

TEST(Sample, CauchyStressIsMinusThePressureTensor) {
  const Mat3 s = cauchy_stress({1, 2, 3, 4, 5, 6});
  EXPECT_EQ(s[0][0], -1);
  EXPECT_EQ(s[1][1], -2);
  EXPECT_EQ(s[2][2], -3);
  EXPECT_EQ(s[0][1], -4);
  EXPECT_EQ(s[1][0], -4);
  EXPECT_EQ(s[0][2], -5);
  EXPECT_EQ(s[1][2], -6);
  RawState raw;
  raw.cell = Cell{1, 1, 1, 0, 0, 0};
  EXPECT_TRUE(raw_state_finite(raw));
  raw.pressure[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(raw_state_finite(raw));
}

SeriesRow flowing_row(std::int64_t step, double time, double rate, double phi, double lz = 10) {
  SeriesRow r{};
  r[series_column("step")] = static_cast<double>(step);
  r[series_column("time")] = time;
  r[series_column("shear_rate")] = rate;
  r[series_column("phi")] = phi;
  r[series_column("lx")] = 10;
  r[series_column("ly")] = 10;
  r[series_column("lz")] = lz;
  return r;
}

TEST(RunMonitor, ArrestNeedsTheWholeWindowOnceDense) {
  RunParams params;
  params.arrest_window_time = 100;
  RunMonitor m(params, 1.0);
  // Dilute and slow: never arrest.
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(m.observe(flowing_row(i, 2.0 * i, 0.0, 0.3)).stop, StopReason::none);
  }
  // Dense and slow: arrest after 100 time units, not before.
  StopReason last = StopReason::none;
  int stopped_at = -1;
  for (int i = 100; i < 200 && last == StopReason::none; ++i) {
    last = m.observe(flowing_row(i, 2.0 * i, 1e-12, 0.63)).stop;
    if (last != StopReason::none) stopped_at = i;
  }
  EXPECT_EQ(last, StopReason::arrested);
  EXPECT_EQ(stopped_at, 150);
  // A flowing sample resets the window.
  RunMonitor fresh(params, 1.0);
  for (int i = 0; i < 40; ++i) fresh.observe(flowing_row(i, 2.0 * i, 1e-12, 0.63));
  fresh.observe(flowing_row(40, 80, 1e-3, 0.63));
  for (int i = 41; i < 80; ++i) {
    EXPECT_EQ(fresh.observe(flowing_row(i, 2.0 * i, 1e-12, 0.63)).stop, StopReason::none);
  }
}

TEST(RunMonitor, BoxGuardAndNumericFailure) {
  RunParams params;
  params.min_box_height = 3.0;
  RunMonitor m(params, 1.0);
  EXPECT_EQ(m.observe(flowing_row(1, 1, 1e-3, 0.6, 3.5)).stop, StopReason::none);
  const SampleVerdict v = m.observe(flowing_row(2, 2, 1e-3, 0.6, 2.5));
  EXPECT_EQ(v.stop, StopReason::box_guard);
  EXPECT_NE(v.reason.find("box height"), std::string::npos) << v.reason;
  EXPECT_EQ(m.observe(flowing_row(3, 3, std::nan(""), 0.6)).stop, StopReason::numeric);
}

TEST(RunMonitor, DecisionPointsGrowByTenPercentAfterMinSteps) {
  RunParams params;
  params.min_steps = 10000;
  params.sample_interval = 100;
  RunMonitor m(params, 1.0);
  std::vector<std::int64_t> due;
  for (std::int64_t step = 100; step <= 20000; step += 100) {
    if (m.decision_due(step)) due.push_back(step);
  }
  ASSERT_FALSE(due.empty());
  EXPECT_EQ(due.front(), 10000);
  EXPECT_EQ(due[1], 11000);
  EXPECT_LE(due.size(), 9u);
}

TEST(RunMonitor, StateRoundTripsThroughJson) {
  RunParams params;
  RunMonitor a(params, 1.0);
  for (int i = 0; i < 300; ++i) a.observe(flowing_row(i, i, 1e-3 * (1 + 0.1 * std::sin(i)), 0.6));
  RunMonitor b(params, 1.0);
  b.restore(nlohmann::json::parse(a.to_json().dump()));
  EXPECT_EQ(a.to_json(), b.to_json());
  EXPECT_EQ(a.samples(), b.samples());
}

/// Scans FILE for analyse_run.
SeriesScan file_scan(const fs::path& file) {
  return [file](std::int64_t first, const std::function<void(const SeriesValues&)>& visit) {
    scan_series(file, first, [&visit](std::int64_t, const SeriesRow& row) { visit(row); });
  };
}

/// 4,000 samples, each fed to M and written to NAME: a ramp for the first 200, then stationary
/// noise in a box sheared at a constant rate under a constant stress; with BURST >= 0, a burst
/// of the box (kinetic energy x100, phi -0.03) at sample BURST.
fs::path stationary_series_after_a_ramp(const std::string& name, RunMonitor& m, int burst = -1) {
  auto file = temp_file(name);
  std::uint64_t state = 12345;
  auto noise = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5;
  };
  SeriesWriter w = SeriesWriter::create(file);
  double xy = 0;
  for (int i = 0; i < 4000; ++i) {
    SeriesRow r = flowing_row(std::int64_t{100} * (i + 1), 2.0 * (i + 1), 1e-3, 0.6);
    const double ramp = i < 200 ? 1.0 - i / 200.0 : 0.0;
    xy += 1e-3 * 10 * 2.0;
    r[series_column("xy")] = std::remainder(xy, 10.0);
    r[series_column("sigma_xx")] = r[series_column("sigma_yy")] = r[series_column("sigma_zz")] =
        -1e-3;
    r[series_column("pressure")] = 1e-3;
    r[series_column("sigma_xy")] = 3e-4 * (1 + 0.01 * noise());
    r[series_column("mu")] = 0.3 + ramp + 0.02 * noise();
    r[series_column("phi")] = 0.6 - 0.1 * ramp + 0.001 * noise();
    r[series_column("I")] = 0.01 + 0.1 * ramp + 0.001 * noise();
    r[series_column("beta")] = 1.0;
    r[series_column("ke")] = 1e-6 * (1 + 0.2 * noise());
    if (i == burst) r[series_column("ke")] = 1e-4;
    if (i == burst + 1) r[series_column("phi")] -= 0.03;
    w.append(r);
    m.observe(r);
  }
  return file;
}

TEST(RunMonitor, ConvergesOnAStationarySeriesAfterATransient) {
  // A ramp for the first 200 samples, then stationary noise in a box sheared at a constant
  // rate under a constant stress: the transient end is found near 200 and the precision targets
  // hold once enough steady samples exist.
  RunParams params;
  params.steady.min_steady_samples = 256;
  RunMonitor m(params, 1.0);
  const auto file = stationary_series_after_a_ramp("monitor.csv", m);
  const auto end = m.transient_end();
  ASSERT_TRUE(end.has_value());
  EXPECT_NEAR(static_cast<double>(*end), 200.0, 40.0);
  const DecisionCheck check = m.check(file, 1.91);
  EXPECT_TRUE(check.converged) << check.why_not;
  const RunAnalysis a =
      analyse_run(StopCause::converged, "", end, 4000, file_scan(file), params, 1.0, 1.91);
  EXPECT_EQ(a.status, "done") << a.reason;
  EXPECT_TRUE(a.converged);
  EXPECT_NEAR(a.window.estimates.at("mu").value, 0.3, 0.002);
  EXPECT_NEAR(a.window.estimates.at("phi").value, 0.6, 1e-3);
  EXPECT_NEAR(std::fabs(a.window.estimates.at("beta").value), 1.0, 1e-9);
  EXPECT_EQ(a.window.intervals, 4000 - *end - 1);
  fs::remove(file);
}

TEST(RunMonitor, ABurstInTheSteadyWindowIsNeverADoneRun) {
  RunParams params;
  params.steady.min_steady_samples = 256;
  RunMonitor m(params, 1.0);
  const fs::path file = stationary_series_after_a_ramp("monitor-burst.csv", m, 3000);
  const auto end = m.transient_end();
  ASSERT_TRUE(end.has_value());
  const DecisionCheck check = m.check(file, 1.91);
  EXPECT_FALSE(check.converged);
  EXPECT_NE(check.why_not.find("disturbance(s) in the steady window: step 300100"),
            std::string::npos)
      << check.why_not;
  const RunAnalysis a =
      analyse_run(StopCause::max_steps, "", end, 4000, file_scan(file), params, 1.0, 1.91);
  EXPECT_EQ(a.status, "not_steady");
  EXPECT_NE(a.reason.find("1 disturbance(s) in the steady window"), std::string::npos) << a.reason;
  ASSERT_EQ(a.disturbances.size(), 1u);
  EXPECT_EQ(a.disturbances[0].step, 300100);
  EXPECT_NEAR(a.disturbances[0].ke_ratio, 100, 30);
  EXPECT_NEAR(a.disturbances[0].phi_drop, 0.03, 0.003);
  EXPECT_EQ(result_of(a, 100).disturbances, a.disturbances);
  fs::remove(file);
}

TEST(RunMonitor, ABurstInTheTransientIsRecordedButLeavesTheRunDone) {
  RunParams params;
  params.steady.min_steady_samples = 256;
  RunMonitor m(params, 1.0);
  const fs::path file = stationary_series_after_a_ramp("monitor-early-burst.csv", m, 150);
  const RunAnalysis a = analyse_run(StopCause::converged, "", m.transient_end(), 4000,
                                    file_scan(file), params, 1.0, 1.91);
  EXPECT_EQ(a.status, "done") << a.reason;
  ASSERT_EQ(a.disturbances.size(), 1u);
  EXPECT_EQ(a.disturbances_in_window, 0);
  fs::remove(file);
}

TEST(RunMonitor, AShortSteadyPartDoesNotConverge) {
  const auto file = temp_file("monitor-short.csv");
  RunParams params;
  RunMonitor m(params, 1.0);
  {
    SeriesWriter w = SeriesWriter::create(file);
    for (int i = 0; i < 100; ++i) {
      SeriesRow r = flowing_row(std::int64_t{100} * (i + 1), 2.0 * (i + 1), 1e-3, 0.6 - 0.001 * i);
      r[series_column("mu")] = 0.3 - 0.001 * i;
      r[series_column("I")] = 0.01;
      w.append(r);
      m.observe(r);
    }
  }
  EXPECT_FALSE(m.check(file, 1.91).converged);
  fs::remove(file);
}

TEST(LammpsInput, ProtocolCommandsCarryThePhysicsSettings) {
  JobSpec spec;
  spec.N = 10;
  spec.P = 1e-3;
  spec.mu_ext = 0.25;
  std::string all;
  for (const auto& c : protocol_commands(spec)) all += c + "\n";
  for (const char* expected :
       {"pair_style gran/hooke 1 0.0 0.5 0.0 0.0 0", "nph/sphere x 0.001 0.001 0.2256",
        "xy 0.00025 0.00025 0.2256", "xz 0 0 0.2256", "couple none", "drag 0.05", "pchain 0",
        "nreset 1", "ptemp 1", "flip yes", "fabric radius contact", "contact/atom", "timestep 0.02",
        "neighbor 0.2 bin", "neigh_modify delay 0 every 1 check yes"}) {
    EXPECT_NE(all.find(expected), std::string::npos) << expected << "\n" << all;
  }
  const auto fresh = fresh_start_commands(spec, "/x/initial.data");
  EXPECT_EQ(fresh.front(), "units lj");
  EXPECT_NE(std::find(fresh.begin(), fresh.end(), "read_data \"/x/initial.data\""), fresh.end());
  const auto resumed = resume_commands(spec, "/x/c.restart");
  EXPECT_NE(std::find(resumed.begin(), resumed.end(), "read_restart \"/x/c.restart\" remap"),
            resumed.end());
}

}  // namespace
}  // namespace rheo::worker

namespace rheo::worker {
namespace {

TEST(RunAnalysis, MeanFlowOfASimpleShearSeriesThroughFlips) {
  // Simple shear at g = 2e-3 with noisy stresses; the cells flip several times. The mean flow
  // must be exactly simple shear (|beta| = 1, mu = tau/P) and the time-integrated rate g.
  const auto file = fs::temp_directory_path() / ("rheo_meanflow_" + std::to_string(::getpid()));
  const double g = 2e-3, length = 8.0, dt = 2.0;
  {
    SeriesWriter w = SeriesWriter::create(file);
    double xy = 0;
    for (int i = 1; i <= 2000; ++i) {
      xy += g * length * dt;
      SeriesRow r{};
      r[series_column("step")] = 100.0 * i;
      r[series_column("time")] = dt * i;
      r[series_column("lx")] = r[series_column("ly")] = r[series_column("lz")] = length;
      r[series_column("xy")] = xy - length * std::nearbyint(xy / length);
      const double wobble = 1e-4 * std::sin(0.7 * i);
      r[series_column("sigma_xx")] = r[series_column("sigma_yy")] = r[series_column("sigma_zz")] =
          -1e-3 + wobble;
      r[series_column("sigma_xy")] = 2.5e-4 + wobble;
      r[series_column("beta")] = i % 2 == 0 ? 0.8 : -0.9;
      w.append(r);
    }
  }
  const RunAnalysis a =
      analyse_run(StopCause::max_steps, "", 0, 2000, file_scan(file), RunParams{}, 1.0, 1.91);
  EXPECT_EQ(a.window.intervals, 1999);
  const auto& e = a.window.estimates;
  EXPECT_NEAR(std::fabs(e.at("beta").value), 1.0, 1e-9);  // per-sample beta (0.8, -0.9) unused
  EXPECT_NEAR(e.at("shear_rate").value, g, 1e-9);
  EXPECT_NEAR(e.at("mu").value, 0.25, 1e-3);
  EXPECT_NEAR(e.at("pressure").value, 1e-3, 1e-6);
  EXPECT_NEAR(a.run_strain, g * dt * 1999, 1e-6);
  fs::remove(file);
}

}  // namespace
}  // namespace rheo::worker
