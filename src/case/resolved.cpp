#include "resolved.hpp"

#include <yaml-cpp/yaml.h>

#include "ccdm/case/registry.hpp"
#include "reader.hpp"

namespace ccdm::input::detail {

namespace {

std::string num(double x) { return fmt_number(x); }

void vec(YAML::Emitter& out, const char* key, const Vec3& v) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << num(v.x) << num(v.y) << num(v.z)
      << YAML::EndSeq;
}

void cells(YAML::Emitter& out, const char* key, const std::array<int, 3>& c) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << c[0] << c[1] << c[2] << YAML::EndSeq;
}

template <class E>
void choice(YAML::Emitter& out, const char* key, E value) {
  out << YAML::Key << key << YAML::Value << std::string(name_of(value));
}

void kv(YAML::Emitter& out, const char* key, double x) { out << YAML::Key << key << YAML::Value << num(x); }

}  // namespace

std::string resolved_yaml(const Case& c) {
  YAML::Emitter out;
  out.SetBoolFormat(YAML::OnOffBool);
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << c.name;

  out << YAML::Key << "domain" << YAML::Value << YAML::BeginMap;
  vec(out, "lo", c.domain.lo);
  vec(out, "hi", c.domain.hi);
  vec(out, "gravity", c.domain.gravity);
  out << YAML::Key << "boundaries" << YAML::Value << YAML::Flow << YAML::BeginMap;
  const char* axes[3] = {"x", "y", "z"};
  for (std::size_t a = 0; a < 3; ++a) choice(out, axes[a], c.domain.boundaries[a]);
  out << YAML::EndMap << YAML::EndMap;

  out << YAML::Key << "materials" << YAML::Value << YAML::BeginMap;
  for (const auto& m : c.materials) {
    out << YAML::Key << m.name << YAML::Value << YAML::Flow << YAML::BeginMap;
    kv(out, "density", m.density);
    kv(out, "youngs_modulus", m.youngs_modulus);
    kv(out, "poisson_ratio", m.poisson_ratio);
    kv(out, "sliding_friction", m.sliding_friction);
    kv(out, "rolling_friction", m.rolling_friction);
    kv(out, "damping", m.damping);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  out << YAML::Key << "wall_material" << YAML::Value << c.materials[static_cast<std::size_t>(c.wall_material)].name;

  out << YAML::Key << "species" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : c.species) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << s.name;
    kv(out, "diameter", s.diameter);
    out << YAML::Key << "count" << YAML::Value << s.count;
    out << YAML::Key << "material" << YAML::Value << c.materials[static_cast<std::size_t>(s.material)].name;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  out << YAML::Key << "contact" << YAML::Value << YAML::BeginMap;
  choice(out, "model", c.contact.model);
  switch (c.contact.model) {
    case ContactModel::hertz_mindlin:
      kv(out, "damping_prefactor", c.contact.damping_prefactor);
      break;
    case ContactModel::hertz_restitution:
      kv(out, "restitution", c.contact.restitution);
      break;
    case ContactModel::linear_spring_dashpot:
      kv(out, "normal_stiffness", c.contact.normal_stiffness);
      kv(out, "tangential_stiffness", c.contact.tangential_stiffness);
      kv(out, "restitution", c.contact.restitution);
      break;
  }
  choice(out, "tensile_force", c.contact.tensile_force);
  kv(out, "neighbor_skin", c.contact.neighbor_skin);
  out << YAML::EndMap;

  out << YAML::Key << "insertion" << YAML::Value << YAML::BeginMap;
  choice(out, "method", c.insertion.method);
  if (c.insertion.method == InsertionMethod::random) {
    out << YAML::Key << "region" << YAML::Value << YAML::BeginMap;
    vec(out, "lo", c.insertion.region_lo);
    vec(out, "hi", c.insertion.region_hi);
    out << YAML::EndMap;
    out << YAML::Key << "seed" << YAML::Value << c.insertion.seed;
  } else {
    out << YAML::Key << "file" << YAML::Value << c.insertion.file;
  }
  out << YAML::EndMap;

  out << YAML::Key << "time" << YAML::Value << YAML::BeginMap;
  kv(out, "dt", c.dt);
  out << YAML::EndMap;

  if (c.gas) {
    const Gas& g = *c.gas;
    out << YAML::Key << "gas" << YAML::Value << YAML::BeginMap;
    kv(out, "density", g.density);
    kv(out, "viscosity", g.viscosity);
    cells(out, "cells", g.cells);
    choice(out, "formulation", g.formulation);
    choice(out, "drag", g.drag);
    choice(out, "di_felice_form", g.di_felice_form);
    out << YAML::Key << "coupling_scheme" << YAML::Value << g.coupling_scheme;
    out << YAML::Key << "coupling_interval" << YAML::Value << g.coupling_interval;
    choice(out, "voidage", g.voidage);
    choice(out, "interpolation", g.interpolation);
    choice(out, "walls", g.walls);
    out << YAML::Key << "solver" << YAML::Value << YAML::Flow << YAML::BeginMap;
    kv(out, "rtol", g.solver.rtol);
    out << YAML::Key << "petsc_options" << YAML::Value << YAML::DoubleQuoted << g.solver.petsc_options;
    out << YAML::EndMap << YAML::EndMap;
  }

  out << YAML::Key << "phases" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : c.phases) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << p.name;
    kv(out, "duration", p.duration);
    out << YAML::Key << "gas" << YAML::Value << p.gas;
    if (p.gas) {
      kv(out, "inlet_velocity", p.inlet_velocity);
      kv(out, "inlet_ramp", p.inlet_ramp);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  out << YAML::Key << "output" << YAML::Value << YAML::BeginMap;
  kv(out, "timeseries_every", c.output.timeseries_every);
  kv(out, "snapshot_every", c.output.snapshot_every);
  kv(out, "checkpoint_every", c.output.checkpoint_every);
  out << YAML::Key << "lacey" << YAML::Value << YAML::Flow << YAML::BeginMap;
  cells(out, "cells", c.output.lacey.cells);
  out << YAML::Key << "min_particles" << YAML::Value << c.output.lacey.min_particles;
  out << YAML::EndMap;
  out << YAML::Key << "profile" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "layers" << YAML::Value << c.output.profile_layers;
  out << YAML::EndMap;
  out << YAML::EndMap;

  out << YAML::Key << "parallel" << YAML::Value << YAML::Flow << YAML::BeginMap;
  kv(out, "rebalance_threshold", c.parallel.rebalance_threshold);
  out << YAML::Key << "rebalance_every" << YAML::Value << c.parallel.rebalance_every;
  out << YAML::Key << "rebalance_measure" << YAML::Value << c.parallel.rebalance_measure;
  out << YAML::EndMap;

  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace ccdm::input::detail
