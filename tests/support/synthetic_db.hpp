#pragma once
// A synthetic sweep database with known rheology and fluctuation scaling, written through the
// Store (schema, views) and direct inserts (jobs, results, samples), for the fit and report
// tests. Realizations are offset by -eps, 0, +eps so the realization mean is exact.
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheo/analysis.hpp"
#include "rheo/series_derive.hpp"
#include "rheo/store.hpp"

namespace rheo::test {

struct SyntheticState {
  double P;
  long long N;
  double mu_c, A_mu, alpha_mu, phi_c, A_phi, alpha_phi;
};

/// A state's jamming reference and Z - Z_J = A_Z (P^-1/2 I_paper)^alpha_Z (Z_J = 0: none; the
/// shear points then have Z = 4 + 10 I). Isotropic realizations: Z_J + (r - 1) dZ_J, phi_J +
/// (r - 1) dphi_J, r = 0..2, plus one failed isotropic job.
struct SyntheticJamming {
  double Z_J = 0, A_Z = 0, alpha_Z = 0, phi_J = 0.64;
  double dZ_J = 0.02, dphi_J = 0.002;
};

struct SyntheticCampaign {
  std::string name = "synthetic";
  std::vector<SyntheticState> states;
  std::vector<double> I_paper;  ///< the paper's I of each (P, N, mu_ext) point
  double eps_mu = 2e-3, eps_phi = 1e-3;
  double K = 0.01;                        ///< N^a P^b Delta = K (P^c I_paper)^d, d = the paper's d
  bool unusable_point = true;             ///< per state, one extra point: done + arrested + pending
  int series_samples = 50;                ///< samples imported for every done job
  std::vector<SyntheticJamming> jamming;  ///< per state (may be shorter than states)
  double eps_Z = 0.01;                    ///< realization offsets of Z with a jamming reference
};

/// Z of a shear point (realization R) of state SI at I_paper.
inline double synthetic_Z(const SyntheticCampaign& c, std::size_t si, double P, double I, int r) {
  if (si >= c.jamming.size() || c.jamming[si].Z_J == 0) return 4 + 10 * I;
  const SyntheticJamming& j = c.jamming[si];
  return j.Z_J + j.A_Z * std::pow(I / std::sqrt(P), j.alpha_Z) + (r - 1) * c.eps_Z;
}

/// The variance the synthetic database stores for PROPERTY at (P, N, I_paper).
inline double synthetic_delta(const SyntheticCampaign& c, const ScalingExponents& e, double P,
                              long long N, double I) {
  return c.K * std::pow(std::pow(P, e.c) * I, e.paper_d) /
         (std::pow(static_cast<double>(N), e.a) * std::pow(P, e.b));
}

inline void exec_sql(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string m = err ? err : "?";
    sqlite3_free(err);
    throw std::runtime_error("synthetic db: " + m + " in " + sql.substr(0, 200));
  }
}

/// TEXT inside an SQL string literal: its single quotes doubled (names and ids may hold them).
inline std::string sql_escaped(const std::string& text) {
  std::string out;
  for (char ch : text) {
    out += ch;
    if (ch == '\'') out += '\'';
  }
  return out;
}

inline std::string q(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// The sample at STEP, TIME of a simple shear at pressure P with the paper's inertial number
/// I_PAPER and friction MU (dbar = 1, rho_p = 1.91, a 10^3 box), after PREVIOUS (nullptr: the
/// first sample): the measured columns, and the derived ones as the Store recomputes them.
inline SeriesValues simple_shear_sample(const SeriesValues* previous, double step, double time,
                                        double P, double I_paper, double mu, double phi, double Z) {
  const double nan = std::nan("");
  SeriesValues row;
  row.fill(nan);
  auto set = [&row](std::string_view name, double v) { row[series_index(name)] = v; };
  const double L = 10, rho_p = 1.91;
  const double g = 4 * I_paper / std::sqrt(rho_p / P);
  const double xy = previous == nullptr ? 0.0
                                        : (*previous)[series_index("xy")] +
                                              g * L * (time - (*previous)[series_index("time")]);
  set("step", step);
  set("time", time);
  for (const char* n : {"lx", "ly", "lz"}) set(n, L);
  set("xy", xy);
  set("xz", 0);
  set("yz", 0);
  for (const char* n : {"sigma_xx", "sigma_yy", "sigma_zz"}) set(n, -P);
  set("sigma_xy", mu * P);
  set("sigma_xz", 0);
  set("sigma_yz", 0);
  set("phi", phi);
  set("Z", Z);
  for (const char* n :
       {"fabric_xx", "fabric_yy", "fabric_zz", "fabric_xy", "fabric_xz", "fabric_yz", "ke"}) {
    set(n, 0);
  }
  if (previous == nullptr) {
    set("strain", 0);
    set("I", 4 * I_paper);
    set("I_paper", I_paper);
    set("mu", mu);
    set("pressure", P);
  } else {
    SampleHistory history{Cell{L, L, L, (*previous)[series_index("xy")], 0, 0},
                          (*previous)[series_index("time")], (*previous)[series_index("strain")]};
    derive_series_columns(row, 1.0, rho_p, history);
  }
  return row;
}

inline void build_synthetic_db(const std::filesystem::path& path, const SyntheticCampaign& c) {
  auto store = Store::open(path, Store::Mode::read_write);
  sqlite3* db = store->handle();
  exec_sql(db, "BEGIN");
  exec_sql(db, "INSERT INTO campaigns (name, source, hash, created_at, updated_at) VALUES ('" +
                   sql_escaped(c.name) + "', '{}', '0', 'then', 'then')");
  const std::string cid =
      "(SELECT campaign_id FROM campaigns WHERE name = '" + sql_escaped(c.name) + "')";
  int job = 0;
  std::vector<std::pair<std::string, std::vector<SeriesValues>>> series;
  auto add_job = [&](int state, const SyntheticState& s, double I, int r, const char* status,
                     bool with_result) {
    const double Z = synthetic_Z(c, static_cast<std::size_t>(state), s.P, I, r);
    const std::string id = c.name.substr(0, 3) + "j" + std::to_string(job++);
    const std::string qid = sql_escaped(id);
    const double mu = s.mu_c + s.A_mu * std::pow(I, s.alpha_mu) + (r - 1) * c.eps_mu;
    const double phi = s.phi_c - s.A_phi * std::pow(I, s.alpha_phi) + (r - 1) * c.eps_phi;
    const double mu_ext = std::round((s.mu_c + s.A_mu * std::pow(I, s.alpha_mu)) * 1e6) / 1e6;
    exec_sql(db,
             "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, job_dir, "
             "status, created_at) VALUES ('" +
                 qid + "', " + std::to_string(s.N) + ", " + q(s.P) + ", " + q(mu_ext) + ", " +
                 std::to_string(r) + ", 1, '{}', '/tmp/" + qid + "', '" + status + "', 'then')");
    exec_sql(db, "INSERT INTO campaign_jobs (campaign_id, job_id, state_index) VALUES (" + cid +
                     ", '" + qid + "', " + std::to_string(state) + ")");
    if (!with_result) return;
    exec_sql(db, "INSERT INTO attempts (job_id, started_at, executor) VALUES ('" + qid +
                     "', 'then', 'local')");
    std::string cols =
        "job_id, attempt_id, status, converged, steps, series_samples, "
        "recorded_at, raw, \"I\", \"I_err\", \"I_paper\", \"I_paper_err\", mu, "
        "mu_err, phi, phi_err, \"Z\", \"Z_err\", \"N1_P\", \"N1_P_err\", "
        "\"N0_P\", \"N0_P_err\"";
    std::string vals = "'" + qid + "', last_insert_rowid(), '" + status + "', 1, 1000, " +
                       std::to_string(c.series_samples) + ", 'then', '{}', " + q(4 * I) + ", " +
                       q(4e-4 * I) + ", " + q(I) + ", " + q(1e-4 * I) + ", " + q(mu) + ", 1e-4, " +
                       q(phi) + ", 5e-5, " + q(Z) + ", 0.01, " + q(0.1 * I) + ", 0.001, " +
                       q(-0.2 * I) + ", 0.001";
    for (const auto& e : paper_scaling_exponents()) {
      cols += ", \"" + e.property + "_var\"";
      vals += ", " + q(synthetic_delta(c, e, s.P, s.N, I));
    }
    exec_sql(db, "INSERT INTO results (" + cols + ") VALUES (" + vals + ")");
    std::vector<SeriesValues> rows;
    rows.reserve(static_cast<std::size_t>(std::max(c.series_samples, 0)));
    for (int k = 0; k < c.series_samples; ++k) {
      rows.push_back(simple_shear_sample(rows.empty() ? nullptr : &rows.back(), k * 100, k * 0.5,
                                         s.P, I * (1 + 0.1 * std::sin(k)), mu + 0.01 * std::cos(k),
                                         phi, Z));
    }
    series.emplace_back(id, std::move(rows));
  };
  for (std::size_t si = 0; si < c.states.size(); ++si) {
    const auto& s = c.states[si];
    for (double I : c.I_paper)
      for (int r = 0; r < 3; ++r) add_job(static_cast<int>(si), s, I, r, "done", true);
    if (c.unusable_point) {
      add_job(static_cast<int>(si), s, 1e-4, 0, "done", true);
      add_job(static_cast<int>(si), s, 1e-4, 1, "arrested", true);
      add_job(static_cast<int>(si), s, 1e-4, 2, "pending", false);
    }
    if (si < c.jamming.size() && c.jamming[si].Z_J != 0) {
      const SyntheticJamming& j = c.jamming[si];
      for (int r = 0; r < 4; ++r) {
        const std::string id = c.name.substr(0, 3) + "iso" + std::to_string(job++);
        const std::string qid = sql_escaped(id);
        const bool jammed = r < 3;
        exec_sql(db,
                 "INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, job_dir, "
                 "status, created_at, kind) VALUES ('" +
                     qid + "', " + std::to_string(s.N) + ", " + q(s.P) + ", 0, " +
                     std::to_string(r) + ", 1, '{}', '/tmp/" + qid + "', '" +
                     (jammed ? "done" : "failed") + "', 'then', 'isotropic')");
        exec_sql(db, "INSERT INTO campaign_jobs (campaign_id, job_id, state_index) VALUES (" + cid +
                         ", '" + qid + "', " + std::to_string(si) + ")");
        if (!jammed) continue;
        exec_sql(db, "INSERT INTO attempts (job_id, started_at, executor) VALUES ('" + qid +
                         "', 'then', 'local')");
        exec_sql(db,
                 "INSERT INTO results (job_id, attempt_id, status, converged, steps, "
                 "series_samples, recorded_at, raw, \"Z\", \"Z_err\", phi, phi_err, pressure) "
                 "VALUES ('" +
                     qid + "', last_insert_rowid(), 'done', 1, 5000, 0, 'then', '{}', " +
                     q(j.Z_J + (r - 1) * j.dZ_J) + ", 0, " + q(j.phi_J + (r - 1) * j.dphi_J) +
                     ", 0, " + q(s.P) + ")");
      }
    }
  }
  exec_sql(db, "COMMIT");
  for (const auto& [id, rows] : series) store->store_series(id, rows, 1.0);
}

}  // namespace rheo::test
