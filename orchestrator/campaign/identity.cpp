#include <bit>
#include <cstdio>
#include <string_view>

#include "rheo/campaign.hpp"

namespace rheo {
namespace {

constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;
constexpr std::uint64_t kSeedDomain = 0x72686565642d7364ULL;  // distinguishes seed streams
constexpr std::uint32_t kLargestSeed = 2147483647U;           // 2^31 - 1, LAMMPS' limit

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// -0.0 and 0.0 are the same applied stress; hash them alike.
std::uint64_t double_bits(double value) {
  return std::bit_cast<std::uint64_t>(value == 0.0 ? 0.0 : value);
}

}  // namespace

nlohmann::json job_identity(const JobSpec& spec) {
  nlohmann::json run = to_json(spec.run);
  // Neither changes the trajectory or its classification: they only decide how often the
  // worker saves its state and reports progress.
  run.erase("checkpoint_interval");
  run.erase("progress_interval_s");
  // Fields added after identity version 1 enter the identity only when they differ from their
  // defaults, so that the jobs of existing campaigns keep their ids (and their results).
  if (spec.run.precision == PrecisionTargets{}) run.erase("precision");
  // The jamming criteria decide only an isotropic job's run.
  if (spec.kind == JobKind::shear || spec.run.jamming == JammingCriteria{}) run.erase("jamming");
  nlohmann::json identity = {{"identity", "rheosweep.job-identity/1"},
                             {"N", spec.N},
                             {"P", spec.P},
                             {"mu_ext", spec.mu_ext == 0.0 ? 0.0 : spec.mu_ext},
                             {"seed", spec.seed},
                             {"protocol", to_json(spec.protocol)},
                             {"run", run}};
  // Likewise the kind: shear jobs hash as they did before kinds existed.
  if (spec.kind != JobKind::shear) identity["kind"] = to_string(spec.kind);
  return identity;
}

namespace {

std::string id_text(std::string_view dump) {
  std::uint64_t hash = kFnvOffset;
  for (const unsigned char byte : dump) {
    hash ^= byte;
    hash *= kFnvPrime;
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(splitmix64(hash)));
  return text;
}

}  // namespace

std::string job_id_from_identity(const nlohmann::json& identity) {
  return id_text(identity.dump());
}

PointIdentity::PointIdentity(const nlohmann::json& state_identity)
    : identity_(state_identity, {"mu_ext", "seed"}) {}

std::string PointIdentity::job_id(double mu_ext, std::uint32_t seed) const {
  return id_text(identity_.fill({mu_ext == 0.0 ? 0.0 : mu_ext, seed}));
}

std::uint32_t derive_seed(std::uint64_t campaign_seed, double P, std::int64_t N, double mu_ext,
                          int realization, std::uint32_t salt) {
  std::uint64_t h = splitmix64(campaign_seed ^ kSeedDomain);
  h = splitmix64(h ^ double_bits(P));
  h = splitmix64(h ^ static_cast<std::uint64_t>(N));
  h = splitmix64(h ^ double_bits(mu_ext));
  h = splitmix64(h ^ static_cast<std::uint64_t>(realization));
  h = splitmix64(h ^ salt);
  return 1U + static_cast<std::uint32_t>(h % kLargestSeed);
}

double job_cost(const JobSpec& spec) {
  return static_cast<double>(spec.N) * static_cast<double>(spec.run.max_steps);
}

}  // namespace rheo
