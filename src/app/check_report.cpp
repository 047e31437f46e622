#include "check_report.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "ccdm/case/registry.hpp"

namespace ccdm::app {

using input::name_of;

double total_duration(const Case& c) {
  double t = 0;
  for (const auto& p : c.phases) t += p.duration;
  return t;
}

std::vector<std::string> module_lines(const Case& c) {
  std::vector<std::string> out;
  const bool any_gas_phase = std::any_of(c.phases.begin(), c.phases.end(), [](const Phase& p) { return p.gas; });
  if (!c.gas) {
    out.emplace_back("gas: off — no gas block");
  } else if (!any_gas_phase) {
    out.emplace_back("gas: off — every phase has gas: off (the gas block is not used)");
  } else {
    const Gas& g = *c.gas;
    out.push_back(fmt::format("gas: on — {} cells ({} x {} x {}), density {} kg/m^3, viscosity {} Pa s",
                              static_cast<long long>(g.cells[0]) * g.cells[1] * g.cells[2], g.cells[0], g.cells[1],
                              g.cells[2], g.density, g.viscosity));
    out.push_back(fmt::format("  formulation: {} — {}", name_of(g.formulation), input::description_of(g.formulation)));
    if (g.drag == DragLaw::di_felice)
      out.push_back(fmt::format("  drag: {} ({} form) — {}", name_of(g.drag), name_of(g.di_felice_form),
                                input::description_of(g.di_felice_form)));
    else
      out.push_back(fmt::format("  drag: {} — {}", name_of(g.drag), input::description_of(g.drag)));
    out.push_back(fmt::format("  coupling scheme {}, every {} DEM step(s) (gas step {} s)", g.coupling_scheme,
                              g.coupling_interval, c.dt * g.coupling_interval));
    out.push_back(fmt::format("  voidage: {}; gas side walls: {}", name_of(g.voidage), name_of(g.walls)));
    for (int a = 0; a < 3; ++a)
      if (g.cells[static_cast<std::size_t>(a)] == 1)
        out.push_back(fmt::format("  gas is two-dimensional: one cell along {}", a == 0 ? "x" : (a == 1 ? "y" : "z")));
  }
  std::string contact =
      fmt::format("contact: {} — {}", name_of(c.contact.model), input::description_of(c.contact.model));
  out.push_back(contact);
  switch (c.contact.model) {
    case ContactModel::hertz_mindlin:
      out.push_back(fmt::format("  damping prefactor {} (materials.*.damping)", c.contact.damping_prefactor));
      break;
    case ContactModel::hertz_restitution:
      out.push_back(fmt::format("  restitution {}", c.contact.restitution));
      break;
    case ContactModel::linear_spring_dashpot:
      out.push_back(fmt::format("  normal stiffness {} N/m, tangential stiffness {} N/m, restitution {}",
                                c.contact.normal_stiffness, c.contact.tangential_stiffness, c.contact.restitution));
      break;
  }
  out.push_back(fmt::format("  tensile force: {} — {}", name_of(c.contact.tensile_force),
                            input::description_of(c.contact.tensile_force)));
  double mu_max = 0, mur_max = 0;
  for (const auto& m : c.materials) {
    mu_max = std::max(mu_max, m.sliding_friction);
    mur_max = std::max(mur_max, m.rolling_friction);
  }
  out.push_back(mu_max > 0 ? fmt::format("tangential friction: on (sliding_friction up to {})", mu_max)
                           : std::string("tangential friction: off — sliding_friction is 0 for every material"));
  out.push_back(mur_max > 0 ? fmt::format("rolling friction: on (rolling_friction up to {} m)", mur_max)
                            : std::string("rolling friction: off — rolling_friction is 0 for every material"));
  out.push_back(c.species.size() > 1 ? fmt::format("per-species diagnostics: on ({} species)", c.species.size())
                                     : std::string("per-species diagnostics: off — one species"));
  std::string periodic;
  for (int a = 0; a < 3; ++a)
    if (c.domain.boundaries[static_cast<std::size_t>(a)] == BoundaryKind::periodic)
      periodic += std::string(periodic.empty() ? "" : ", ") + (a == 0 ? "x" : (a == 1 ? "y" : "z"));
  out.push_back(periodic.empty() ? std::string("periodic boundaries: off — walls on every face")
                                 : "periodic boundaries: on along " + periodic);
  switch (c.insertion.method) {
    case InsertionMethod::random:
      out.push_back(fmt::format("insertion: random non-overlapping, seed {}", c.insertion.seed));
      break;
    case InsertionMethod::file:
      out.push_back("insertion: from the particle file " + c.insertion.file);
      break;
    case InsertionMethod::checkpoint:
      out.push_back("insertion: the particles of the checkpoint " + c.insertion.file);
      break;
  }
  out.push_back(fmt::format("timeseries: every {} s", c.output.timeseries_every));
  out.push_back(c.output.snapshot_every > 0 ? fmt::format("snapshots: every {} s", c.output.snapshot_every)
                                            : std::string("snapshots: off — snapshot_every is 0"));
  out.push_back(c.output.checkpoint_every > 0
                    ? fmt::format("checkpoints: every {} s and at the end", c.output.checkpoint_every)
                    : std::string("checkpoints: at the end only — checkpoint_every is 0"));
  return out;
}

std::string check_report(const Case& c, const std::vector<std::string>& warnings) {
  std::string s = "# ccdm check: the case is valid\n# modules:\n";
  for (const auto& l : module_lines(c)) s += "#   " + l + "\n";
  s += "# phases:\n";
  for (const auto& p : c.phases) {
    if (p.gas)
      s += fmt::format("#   {}: {} s, gas on, inlet velocity {} m/s\n", p.name, p.duration, p.inlet_velocity);
    else
      s += fmt::format("#   {}: {} s, gas off\n", p.name, p.duration);
  }
  if (warnings.empty()) s += "# warnings: none\n";
  for (const auto& w : warnings) s += "# warning: " + w + "\n";
  const double n = static_cast<double>(c.total_particles());
  const double cells = c.gas ? static_cast<double>(c.gas->cells[0]) * c.gas->cells[1] * c.gas->cells[2] : 0.0;
  const double bytes = n * kBytesPerParticle + cells * kBytesPerGasCell;
  s += fmt::format("# memory estimate: {:.3g} MB ({} particles x {} B + {} gas cells x {} B)\n", bytes / 1e6,
                   c.total_particles(), kBytesPerParticle, cells, kBytesPerGasCell);
  if (c.insertion.method == InsertionMethod::checkpoint)
    s += "# note: the particles come from the checkpoint; the estimates use the species counts of the case\n";
  const double steps = total_duration(c) / c.dt;
  s += fmt::format("# estimated cost: {:.3g} particle-steps ({} particles x {:.6g} s / {:.6g} s = {:.0f} steps)\n",
                   n * steps, c.total_particles(), total_duration(c), c.dt, steps);
  return s;
}

}  // namespace ccdm::app
