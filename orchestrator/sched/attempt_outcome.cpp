#include "rheo/attempt_outcome.hpp"

#include <array>
#include <utility>

namespace rheo {
namespace {

constexpr std::array<std::pair<AttemptOutcome, std::string_view>, 9> kWords{{
    {AttemptOutcome::result, "result"},
    {AttemptOutcome::failed, "failed"},
    {AttemptOutcome::crashed, "crashed"},
    {AttemptOutcome::lost, "lost"},
    {AttemptOutcome::launch_failed, "launch_failed"},
    {AttemptOutcome::timeout, "timeout"},
    {AttemptOutcome::checkpointed, "checkpointed"},
    {AttemptOutcome::interrupted, "interrupted"},
    {AttemptOutcome::invalid_result, "invalid_result"},
}};

}  // namespace

std::string to_string(AttemptOutcome outcome) {
  for (const auto& [value, word] : kWords) {
    if (value == outcome) return std::string(word);
  }
  return "unknown";
}

std::optional<AttemptOutcome> parse_attempt_outcome(std::string_view word) {
  for (const auto& [value, name] : kWords) {
    if (name == word) return value;
  }
  return std::nullopt;
}

std::string attempt_outcome_names() {
  std::string out;
  for (const auto& entry : kWords) {
    if (!out.empty()) out += ", ";
    out += entry.second;
  }
  return out;
}

}  // namespace rheo
