// `rheosweep validate`.
#include <iostream>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "rheo/campaign.hpp"

namespace rheo::cli {

int cmd_validate(const std::filesystem::path& file) {
  const auto campaign = load_campaign(file);
  std::cout << file.string() << ": valid campaign \"" << campaign.name
            << "\": " << campaign.states.size() << " states, " << campaign.jobs.size()
            << " simulations\n";
  return kExitSuccess;
}

}  // namespace rheo::cli
