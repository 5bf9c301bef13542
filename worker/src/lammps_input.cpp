#include "rheo/worker/lammps_input.hpp"

#include <charconv>

namespace rheo::worker {
namespace {

/// Shortest text that reads back as exactly V.
std::string number(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

}  // namespace

std::string lammps_quote(const std::filesystem::path& path) {
  return "\"" + path.string() + "\"";
}

std::vector<std::string> preamble_commands() {
  return {"units lj", "atom_style sphere", "dimension 3", "boundary p p p", "comm_modify vel yes"};
}

std::vector<std::string> protocol_commands(const JobSpec& spec) {
  const ProtocolParams& p = spec.protocol;
  const std::string P = number(spec.P);
  const std::string tau = number(spec.mu_ext * spec.P);
  const std::string damp = number(p.Pdamp);
  std::vector<std::string> c;
  // Frictionless Hookean spring-dashpot: kt = 0, gamma_t = 0, xmu = 0.
  c.push_back("pair_style gran/hooke " + number(p.k_n) + " 0.0 " + number(p.gamma_n) +
              " 0.0 0.0 0");
  c.emplace_back("pair_coeff * *");
  c.push_back("neighbor " + number(p.neighbor_skin) + " bin");
  c.emplace_back("neigh_modify delay 0 every 1 check yes");
  c.push_back("timestep " + number(p.dt));
  const std::string diagonal = " x " + P + " " + P + " " + damp + " y " + P + " " + P + " " + damp +
                               " z " + P + " " + P + " " + damp;
  // Shear: the full stress tensor. Isotropic (jamming reference): the three diagonal stresses
  // only; the tilts are not barostatted, so no shear stress or shear is imposed.
  const std::string shear =
      spec.kind == JobKind::isotropic
          ? std::string()
          : " xy " + tau + " " + tau + " " + damp + " xz 0 0 " + damp + " yz 0 0 " + damp;
  c.push_back(std::string("fix ") + kStressFix + " all nph/sphere" + diagonal + shear +
              " couple none drag " + number(p.drag) + " pchain 0 nreset 1 ptemp " +
              number(p.ptemp) + (spec.kind == JobKind::isotropic ? "" : " flip yes"));
  c.push_back(std::string("compute ") + kContactCompute + " all contact/atom");
  c.push_back(std::string("compute ") + kContactSumCompute + " all reduce sum c_" +
              kContactCompute);
  c.push_back(std::string("compute ") + kFabricCompute + " all fabric radius contact");
  c.push_back(std::string("compute ") + kKineticCompute + " all ke");
  c.emplace_back("thermo_style custom step atoms press vol");
  c.emplace_back("thermo_modify norm no lost error");
  c.emplace_back("thermo 0");
  return c;
}

std::vector<std::string> fresh_start_commands(const JobSpec& spec,
                                              const std::filesystem::path& data_file) {
  auto c = preamble_commands();
  c.push_back("read_data " + lammps_quote(data_file));
  auto rest = protocol_commands(spec);
  c.insert(c.end(), rest.begin(), rest.end());
  return c;
}

std::vector<std::string> resume_commands(const JobSpec& spec,
                                         const std::filesystem::path& restart_file) {
  auto c = preamble_commands();
  // A checkpoint can land between a tilt passing half a box length and the flip that follows
  // at the next reneighboring; without this read_restart refuses such a box ("Triclinic box
  // skew is too large"). fix nph's flip restores a small tilt at once.
  c.emplace_back("box tilt large");
  // The worker's checkpoints are written between neighbor-list rebuilds (run_loop.cpp,
  // Run::start_capture_and_checkpoint_schedule), so an atom may lie just outside the periodic
  // box: `remap` wraps it back in (with its image flag) instead of losing it.
  c.push_back("read_restart " + lammps_quote(restart_file) + " remap");
  auto rest = protocol_commands(spec);
  c.insert(c.end(), rest.begin(), rest.end());
  return c;
}

}  // namespace rheo::worker
