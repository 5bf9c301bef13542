#include <bit>
#include <cstdio>
#include <stdexcept>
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

std::uint64_t fnv1a(std::uint64_t hash, std::string_view bytes) {
  for (const unsigned char byte : bytes) {
    hash ^= byte;
    hash *= kFnvPrime;
  }
  return hash;
}

std::string id_text(std::uint64_t fnv) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(splitmix64(fnv)));
  return text;
}

}  // namespace

std::string job_id_from_identity(const nlohmann::json& identity) {
  return id_text(fnv1a(kFnvOffset, identity.dump()));
}

PointIdentity::PointIdentity(const nlohmann::json& state_identity) {
  // Markers no number can be: the dump is cut at them. The keys of a dump are sorted, so
  // "mu_ext" comes before "seed".
  nlohmann::json marked = state_identity;
  marked["mu_ext"] = "\x01mu_ext\x01";
  marked["seed"] = "\x01seed\x01";
  const std::string text = marked.dump();
  const std::string mu_marker = nlohmann::json("\x01mu_ext\x01").dump();
  const std::string seed_marker = nlohmann::json("\x01seed\x01").dump();
  const std::size_t mu_at = text.find(mu_marker);
  const std::size_t seed_at = text.find(seed_marker);
  if (mu_at == std::string::npos || seed_at == std::string::npos || seed_at < mu_at) {
    throw std::logic_error("PointIdentity: identity without mu_ext before seed");
  }
  before_mu_ext_ = text.substr(0, mu_at);
  before_seed_ = text.substr(mu_at + mu_marker.size(), seed_at - mu_at - mu_marker.size());
  after_seed_ = text.substr(seed_at + seed_marker.size());
}

std::string PointIdentity::job_id(double mu_ext, std::uint32_t seed) const {
  std::uint64_t hash = fnv1a(kFnvOffset, before_mu_ext_);
  hash = fnv1a(hash, nlohmann::json(mu_ext == 0.0 ? 0.0 : mu_ext).dump());
  hash = fnv1a(hash, before_seed_);
  hash = fnv1a(hash, nlohmann::json(seed).dump());
  return id_text(fnv1a(hash, after_seed_));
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
