// load_case: YAML -> overrides -> schema walk (defaults + validation) -> Case + resolved YAML.
// The schema is SPEC.md's case file; this walk is its one executable definition.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "ccdm/case/load.hpp"
#include "ccdm/core/error.hpp"
#include "overrides.hpp"
#include "reader.hpp"
#include "resolved.hpp"

namespace ccdm::input {

using detail::MapView;
using detail::Reader;

namespace {

constexpr double kMaxRandomFill = 0.55;  // solid fraction above which random insertion fails
const char* const kNameRule = "a name of letters, digits, '.', '_' or '-'";

bool valid_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' || ch == '_' ||
           ch == '-';
  });
}

std::string read_name(const Reader& r, const YAML::Node& n, const std::string& path) {
  const std::string s = r.string(n, path, kNameRule);
  if (!valid_name(s)) r.fail(n, path, "found " + detail::describe(n) + "; expected " + kNameRule);
  return s;
}

std::string vec_text(const Vec3& v) {
  return fmt::format("[{}, {}, {}]", detail::fmt_number(v.x), detail::fmt_number(v.y), detail::fmt_number(v.z));
}

const char* axis_name(int a) { return a == 0 ? "x" : (a == 1 ? "y" : "z"); }

// Looks up `name` among `names`; fails with did-you-mean and the valid choices.
int find_named(const Reader& r, const YAML::Node& n, const std::string& path, const std::string& name,
               const std::vector<std::string>& names, const std::string& what) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  std::string list;
  for (const auto& s : names) list += (list.empty() ? "" : ", ") + s;
  r.fail(n, path,
         "found '" + name + "', which is not " + what + "; " + detail::did_you_mean(name, names) +
             "valid choices are: " + list);
}

void read_domain(const Reader& r, const MapView& root, Case& c) {
  if (!root.has("domain")) root.missing("domain", "a map with lo, hi, gravity, boundaries");
  MapView m(r, root.get("domain"), "domain", {"lo", "hi", "gravity", "boundaries"});
  const std::string vec = "a list of 3 numbers [x, y, z] (m)";
  if (!m.has("lo")) m.missing("lo", vec);
  if (!m.has("hi")) m.missing("hi", vec);
  c.domain.lo = r.vec3(m.get("lo"), "domain.lo", vec);
  c.domain.hi = r.vec3(m.get("hi"), "domain.hi", vec);
  for (int a = 0; a < 3; ++a)
    if (!(c.domain.hi[a] > c.domain.lo[a]))
      r.fail(m.get("hi"), "domain.hi",
             fmt::format("found {} with {} = {} not above domain.lo = {}; expected hi > lo on every axis",
                         vec_text(c.domain.hi), axis_name(a), detail::fmt_number(c.domain.hi[a]),
                         detail::fmt_number(c.domain.lo[a])));
  if (m.has("gravity")) c.domain.gravity = r.vec3(m.get("gravity"), "domain.gravity", "a list of 3 numbers (m/s^2)");
  if (m.has("boundaries")) {
    MapView b(r, m.get("boundaries"), "domain.boundaries", {"x", "y", "z"});
    for (int a = 0; a < 3; ++a)
      if (b.has(axis_name(a)))
        c.domain.boundaries[static_cast<std::size_t>(a)] =
            r.choice<BoundaryKind>(b.get(axis_name(a)), b.path_of(axis_name(a)));
  }
}

void read_materials(const Reader& r, const MapView& root, Case& c) {
  if (!root.has("materials")) root.missing("materials", "a map of material names to their properties");
  const YAML::Node node = root.get("materials");
  if (!node.IsMap() || node.size() == 0)
    r.fail(node, "materials",
           "found " + detail::describe(node) +
               "; expected a map of one or more materials, e.g. glass: {density: "
               "2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3}");
  std::vector<std::string> names;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string name = read_name(r, it->first, "materials");
    const std::string path = "materials." + name;
    if (std::find(names.begin(), names.end(), name) != names.end())
      r.fail(it->first, path, "duplicate material '" + name + "'; each material may appear once");
    names.push_back(name);
    MapView m(r, it->second, path,
              {"density", "youngs_modulus", "poisson_ratio", "sliding_friction", "rolling_friction", "damping"});
    Material mat;
    mat.name = name;
    mat.density = m.number("density", detail::positive("kg/m^3"), std::nullopt);
    mat.youngs_modulus = m.number("youngs_modulus", detail::positive("Pa"), std::nullopt);
    MapView::Range nu;
    nu.lo = -1;
    nu.hi = 0.5;
    nu.lo_open = nu.hi_open = true;
    mat.poisson_ratio = m.number("poisson_ratio", nu, std::nullopt);
    mat.sliding_friction = m.number("sliding_friction", detail::non_negative(), 0.0);
    mat.rolling_friction = m.number("rolling_friction", detail::non_negative("m"), 0.0);
    mat.damping = m.number("damping", detail::non_negative(), 0.0);
    c.materials.push_back(mat);
  }
  if (root.has("wall_material")) {
    const YAML::Node w = root.get("wall_material");
    c.wall_material = find_named(r, w, "wall_material", r.string(w, "wall_material", "a material name"), names,
                                 "a material defined under materials");
  }
}

void read_contact(const Reader& r, const MapView& root, Case& c) {
  if (!root.has("contact")) return;
  MapView m(r, root.get("contact"), "contact",
            {"model", "damping_prefactor", "tensile_force", "restitution", "normal_stiffness", "tangential_stiffness",
             "neighbor_skin"});
  Contact& k = c.contact;
  if (m.has("model")) k.model = r.choice<ContactModel>(m.get("model"), "contact.model");
  const std::string model(name_of(k.model));
  auto unused = [&](const char* key, const char* used_by) {
    if (m.has(key))
      c.load_warnings.push_back(
          fmt::format("contact.{} is ignored with contact.model {} (it is used by {})", key, model, used_by));
  };
  if (m.has("damping_prefactor")) {
    const double p = m.number("damping_prefactor", MapView::Range{}, std::nullopt);
    if (p != 6 && p != 8)
      r.fail(m.get("damping_prefactor"), "contact.damping_prefactor",
             "found " + m.get("damping_prefactor").Scalar() + "; expected 6 or 8 (PHYSICS.md 1.2)");
    k.damping_prefactor = p;
  }
  if (m.has("neighbor_skin")) k.neighbor_skin = m.number("neighbor_skin", detail::positive("m"), std::nullopt);
  if (m.has("tensile_force")) k.tensile_force = r.choice<TensileForce>(m.get("tensile_force"), "contact.tensile_force");
  MapView::Range e;
  e.lo = 0;
  e.lo_open = true;
  e.hi = 1;
  k.restitution = m.number("restitution", e, 0.9);
  switch (k.model) {
    case ContactModel::hertz_mindlin:
      unused("restitution", "hertz-restitution and linear-spring-dashpot; hertz-mindlin uses materials.*.damping");
      unused("normal_stiffness", "linear-spring-dashpot");
      unused("tangential_stiffness", "linear-spring-dashpot");
      break;
    case ContactModel::hertz_restitution:
      unused("damping_prefactor", "hertz-mindlin");
      unused("normal_stiffness", "linear-spring-dashpot");
      unused("tangential_stiffness", "linear-spring-dashpot");
      break;
    case ContactModel::linear_spring_dashpot:
      unused("damping_prefactor", "hertz-mindlin");
      k.normal_stiffness = m.number("normal_stiffness", detail::positive("N/m"), std::nullopt);
      k.tangential_stiffness =
          m.number("tangential_stiffness", detail::non_negative("N/m"), k.normal_stiffness * 2.0 / 7.0);
      break;
  }
  // Validate ignored values too, then keep the Case canonical: a key the model ignores holds its
  // default, so the resolved YAML (which leaves ignored keys out) loads back to the same Case.
  if (k.model != ContactModel::linear_spring_dashpot) {
    if (m.has("normal_stiffness")) m.number("normal_stiffness", detail::positive("N/m"), 0.0);
    if (m.has("tangential_stiffness")) m.number("tangential_stiffness", detail::non_negative("N/m"), 0.0);
    k.normal_stiffness = Contact{}.normal_stiffness;
    k.tangential_stiffness = Contact{}.tangential_stiffness;
  }
  if (k.model != ContactModel::hertz_mindlin) k.damping_prefactor = Contact{}.damping_prefactor;
  if (k.model == ContactModel::hertz_mindlin) k.restitution = Contact{}.restitution;
}

std::string resolve_file(const Reader& r, const YAML::Node& n, const std::string& path, const std::string& case_file) {
  const std::string given = r.string(n, path, "a file name (relative to the case file)");
  if (given.empty()) r.fail(n, path, "found an empty file name; expected a file name (relative to the case file)");
  namespace fs = std::filesystem;
  fs::path p(given);
  if (p.is_relative()) p = fs::absolute(fs::path(case_file)).parent_path() / p;
  p = p.lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(p, ec))
    r.fail(n, path,
           "found '" + given + "', but " + p.string() + " does not exist or is not a file; expected an " +
               "existing file (a relative path is relative to the case file)");
  return p.string();
}

// The insertion method and file come first: species counts depend on them.
void read_insertion_method(const Reader& r, const MapView& root, Case& c, const std::string& case_file) {
  if (!root.has("insertion")) return;
  MapView m(r, root.get("insertion"), "insertion", {"method", "region", "seed", "file"});
  if (m.has("method")) c.insertion.method = r.choice<InsertionMethod>(m.get("method"), "insertion.method");
  if (c.insertion.method == InsertionMethod::random) {
    if (m.has("file")) c.load_warnings.push_back("insertion.file is ignored with insertion.method random");
  } else {
    if (!m.has("file"))
      m.missing("file", "the packing file of insertion.method " + std::string(name_of(c.insertion.method)));
    c.insertion.file = resolve_file(r, m.get("file"), "insertion.file", case_file);
    if (m.has("region"))
      c.load_warnings.push_back("insertion.region is ignored with insertion.method " +
                                std::string(name_of(c.insertion.method)));
    if (m.has("seed"))
      c.load_warnings.push_back("insertion.seed is ignored with insertion.method " +
                                std::string(name_of(c.insertion.method)));
  }
}

void read_species(const Reader& r, const MapView& root, Case& c, std::vector<bool>& count_given) {
  if (!root.has("species")) root.missing("species", "a list of species, e.g. - {name: a, diameter: 0.001, ...}");
  const YAML::Node node = root.get("species");
  if (!node.IsSequence() || node.size() == 0)
    r.fail(node, "species",
           "found " + detail::describe(node) +
               "; expected a list of one or more species, e.g. - {name: flotsam, "
               "diameter: 0.001, count: 100, material: glass}");
  std::vector<std::string> material_names;
  for (const auto& mat : c.materials) material_names.push_back(mat.name);
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string path = "species." + std::to_string(i);
    MapView m(r, node[i], path, {"name", "diameter", "count", "material"});
    Species s;
    if (!m.has("name")) m.missing("name", kNameRule);
    s.name = read_name(r, m.get("name"), m.path_of("name"));
    for (const auto& other : c.species)
      if (other.name == s.name)
        r.fail(m.get("name"), m.path_of("name"), "found '" + s.name + "' a second time; species names must differ");
    s.diameter = m.number("diameter", detail::positive("m"), std::nullopt);
    const bool random = c.insertion.method == InsertionMethod::random;
    count_given.push_back(m.has("count"));
    if (random || m.has("count"))
      s.count = m.integer("count", 0, std::numeric_limits<std::int64_t>::max(), std::nullopt);
    if (m.has("material")) {
      const YAML::Node mn = m.get("material");
      s.material = find_named(r, mn, m.path_of("material"), r.string(mn, m.path_of("material"), "a material name"),
                              material_names, "a material defined under materials");
    } else if (c.materials.size() > 1) {
      m.missing("material", "one of the materials; it may be left out only when there is one material");
    }
    c.species.push_back(s);
  }
}

void read_insertion_rest(const Reader& r, const MapView& root, Case& c, const std::vector<bool>& count_given) {
  Insertion& ins = c.insertion;
  ins.region_lo = c.domain.lo;
  ins.region_hi = c.domain.hi;
  YAML::Node where = root.get("species");
  std::string where_path = "species";
  if (root.has("insertion") && ins.method == InsertionMethod::random) {
    MapView m(r, root.get("insertion"), "insertion", {"method", "region", "seed", "file"});
    if (m.has("seed"))
      ins.seed = static_cast<std::uint64_t>(m.integer("seed", 0, std::numeric_limits<std::int64_t>::max(), 1));
    if (m.has("region")) {
      MapView g(r, m.get("region"), "insertion.region", {"lo", "hi"});
      const std::string vec = "a list of 3 numbers [x, y, z] (m) inside the domain";
      if (g.has("lo")) ins.region_lo = r.vec3(g.get("lo"), "insertion.region.lo", vec);
      if (g.has("hi")) ins.region_hi = r.vec3(g.get("hi"), "insertion.region.hi", vec);
      const YAML::Node at = g.has("hi") ? g.get("hi") : g.node();
      for (int a = 0; a < 3; ++a) {
        if (!(ins.region_hi[a] > ins.region_lo[a]))
          r.fail(at, "insertion.region.hi",
                 fmt::format("found {} with {} = {} not above insertion.region.lo = {}; expected hi > lo on every axis",
                             vec_text(ins.region_hi), axis_name(a), detail::fmt_number(ins.region_hi[a]),
                             detail::fmt_number(ins.region_lo[a])));
        if (ins.region_lo[a] < c.domain.lo[a])
          r.fail(g.has("lo") ? g.get("lo") : g.node(), "insertion.region.lo",
                 fmt::format("found {} with {} = {} below domain.lo = {}; expected a region inside the domain",
                             vec_text(ins.region_lo), axis_name(a), detail::fmt_number(ins.region_lo[a]),
                             detail::fmt_number(c.domain.lo[a])));
        if (ins.region_hi[a] > c.domain.hi[a])
          r.fail(at, "insertion.region.hi",
                 fmt::format("found {} with {} = {} above domain.hi = {}; expected a region inside the domain",
                             vec_text(ins.region_hi), axis_name(a), detail::fmt_number(ins.region_hi[a]),
                             detail::fmt_number(c.domain.hi[a])));
      }
      where = g.node();
      where_path = "insertion.region";
    }
  }
  if (ins.method == InsertionMethod::random) {
    const Vec3 ext = ins.region_hi - ins.region_lo;
    double solid = 0;
    for (const auto& s : c.species) {
      solid += static_cast<double>(s.count) * std::numbers::pi / 6.0 * s.diameter * s.diameter * s.diameter;
      for (int a = 0; a < 3; ++a)
        if (s.count > 0 && s.diameter > ext[a])
          r.fail(where, where_path,
                 fmt::format("the insertion region is {} m along {}, smaller than the diameter {} m of species '{}'; "
                             "expected a region wider than every particle",
                             detail::fmt_number(ext[a]), axis_name(a), detail::fmt_number(s.diameter), s.name));
    }
    const double fraction = solid / (ext.x * ext.y * ext.z);
    if (fraction > kMaxRandomFill)
      r.fail(where, where_path,
             fmt::format("the particles fill {:.3f} of the insertion region volume ({:.4g} m^3 of particles in "
                         "{:.4g} m^3); random non-overlapping insertion cannot fill more than {} — enlarge the "
                         "region or reduce the counts",
                         fraction, solid, ext.x * ext.y * ext.z, kMaxRandomFill));
  } else if (ins.method == InsertionMethod::file) {
    std::vector<PackedParticle> particles;
    try {
      particles = read_packing_csv(ins.file, c);
    } catch (const InputError& e) {
      // Name the case key too: "case.yaml:L:C: insertion.file: packing.csv:LINE: ..."
      const YAML::Node in_node = root.get("insertion");
      const YAML::Node& cin = in_node;
      r.fail(cin["file"], "insertion.file", e.what());
    }
    std::vector<std::int64_t> counts(c.species.size(), 0);
    for (const auto& p : particles) ++counts[static_cast<std::size_t>(p.species)];
    const YAML::Node sp = root.get("species");
    for (std::size_t i = 0; i < c.species.size(); ++i) {
      if (count_given[i] && c.species[i].count != counts[i]) {
        const std::string path = "species." + std::to_string(i) + ".count";
        r.fail(sp[i]["count"], path,
               fmt::format("found {}, but the insertion file {} holds {} particles of species '{}'; with "
                           "insertion.method file leave count out (it comes from the file) or make them agree",
                           c.species[i].count, ins.file, counts[i], c.species[i].name));
      }
      c.species[i].count = counts[i];
    }
  }
}

void read_time(const Reader& r, const MapView& root, Case& c) {
  if (!root.has("time")) return;
  MapView m(r, root.get("time"), "time", {"dt"});
  c.dt = m.number("dt", detail::positive("s"), c.dt);
}

void read_gas(const Reader& r, const MapView& root, Case& c) {
  if (!root.has("gas")) return;
  MapView m(r, root.get("gas"), "gas",
            {"density", "viscosity", "cells", "formulation", "drag", "di_felice_form", "coupling_scheme",
             "coupling_interval", "voidage", "interpolation", "walls", "solver"});
  Gas g;
  g.density = m.number("density", detail::positive("kg/m^3"), g.density);
  g.viscosity = m.number("viscosity", detail::positive("Pa s"), g.viscosity);
  if (m.has("cells")) g.cells = r.cells(m.get("cells"), "gas.cells");
  if (m.has("formulation")) g.formulation = r.choice<Formulation>(m.get("formulation"), "gas.formulation");
  if (m.has("drag")) g.drag = r.choice<DragLaw>(m.get("drag"), "gas.drag");
  if (m.has("di_felice_form")) {
    g.di_felice_form = r.choice<DiFeliceForm>(m.get("di_felice_form"), "gas.di_felice_form");
    if (g.drag != DragLaw::di_felice)
      c.load_warnings.push_back("gas.di_felice_form is ignored with gas.drag " + std::string(name_of(g.drag)));
  }
  if (m.has("coupling_scheme")) {
    const YAML::Node n = m.get("coupling_scheme");
    const std::int64_t s = r.integer(n, "gas.coupling_scheme", "1, 2 or 3 (Feng & Yu 2004)");
    if (s < 1 || s > 3)
      r.fail(n, "gas.coupling_scheme", "found " + n.Scalar() + "; expected 1, 2 or 3 (Feng & Yu 2004)");
    g.coupling_scheme = static_cast<int>(s);
  }
  g.coupling_interval = static_cast<int>(m.integer("coupling_interval", 1, 1000000000, g.coupling_interval));
  if (m.has("voidage")) g.voidage = r.choice<VoidageMethod>(m.get("voidage"), "gas.voidage");
  if (m.has("interpolation")) g.interpolation = r.choice<GasInterpolation>(m.get("interpolation"), "gas.interpolation");
  if (m.has("walls")) g.walls = r.choice<GasWalls>(m.get("walls"), "gas.walls");
  if (m.has("solver")) {
    MapView s(r, m.get("solver"), "gas.solver", {"rtol", "petsc_options"});
    MapView::Range rt;
    rt.lo = 0;
    rt.hi = 1;
    rt.lo_open = rt.hi_open = true;
    g.solver.rtol = s.number("rtol", rt, g.solver.rtol);
    if (s.has("petsc_options")) {
      const YAML::Node n = s.get("petsc_options");
      if (!n.IsNull()) g.solver.petsc_options = r.string(n, "gas.solver.petsc_options", "a string of PETSc options");
    }
  }
  if (c.domain.boundaries[2] == BoundaryKind::periodic) {
    const YAML::Node domain = root.get("domain");
    const YAML::Node& cdomain = domain;  // const access: never inserts
    r.fail(cdomain["boundaries"]["z"], "domain.boundaries.z",
           "periodic, but the gas enters at the bottom face and leaves at the top face; expected z: wall when "
           "there is a gas block");
  }
  c.gas = g;
}

void read_phases(const Reader& r, const MapView& root, Case& c) {
  if (!root.has("phases")) root.missing("phases", "a list of phases, e.g. - {name: settle, duration: 0.5, gas: off}");
  const YAML::Node node = root.get("phases");
  if (!node.IsSequence() || node.size() == 0)
    r.fail(node, "phases",
           "found " + detail::describe(node) +
               "; expected a list of one or more phases, e.g. - {name: settle, "
               "duration: 0.5, gas: off}");
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string path = "phases." + std::to_string(i);
    MapView m(r, node[i], path, {"name", "duration", "gas", "inlet_velocity", "inlet_ramp"});
    Phase ph;
    ph.name = m.has("name") ? read_name(r, m.get("name"), m.path_of("name")) : "phase" + std::to_string(i);
    for (const auto& other : c.phases)
      if (other.name == ph.name)
        r.fail(m.has("name") ? m.get("name") : m.node(), m.path_of("name"),
               "found '" + ph.name + "' a second time; phase names must differ (they name profile_<phase>.csv)");
    ph.duration = m.number("duration", detail::positive("s"), std::nullopt);
    ph.gas = c.has_gas();
    if (m.has("gas")) ph.gas = r.boolean(m.get("gas"), m.path_of("gas"));
    if (!c.has_gas()) {
      if (ph.gas)
        r.fail(m.get("gas"), m.path_of("gas"),
               "found 'on', but the case has no gas block; expected off, or add a gas block");
      for (const char* key : {"inlet_velocity", "inlet_ramp"})
        if (m.has(key))
          r.fail(m.get(key), m.path_of(key),
                 "found " + detail::describe(m.get(key)) +
                     ", but the case has no gas block (every phase is gas off); remove it or add a gas block");
    } else if (!ph.gas) {
      if (m.has("inlet_velocity")) {
        m.number("inlet_velocity", detail::non_negative("m/s"), 0.0);
        c.load_warnings.push_back(path + ".inlet_velocity is ignored: the phase has gas: off");
      }
      if (m.has("inlet_ramp")) {
        m.number("inlet_ramp", detail::non_negative("s"), 0.0);
        c.load_warnings.push_back(path + ".inlet_ramp is ignored: the phase has gas: off");
      }
    } else {
      ph.inlet_velocity = m.number("inlet_velocity", detail::non_negative("m/s"), 0.0);
      ph.inlet_ramp = m.number("inlet_ramp", detail::non_negative("s"), 5e-3);
    }
    c.phases.push_back(ph);
  }
}

void read_output(const Reader& r, const MapView& root, Case& c) {
  if (!root.has("output")) return;
  MapView m(r, root.get("output"), "output",
            {"timeseries_every", "snapshot_every", "checkpoint_every", "lacey", "profile"});
  Output& o = c.output;
  o.timeseries_every = m.number("timeseries_every", detail::positive("s"), o.timeseries_every);
  o.snapshot_every = m.number("snapshot_every", detail::non_negative("s; 0 = none"), o.snapshot_every);
  o.checkpoint_every = m.number("checkpoint_every", detail::non_negative("s; 0 = only at the end"), o.checkpoint_every);
  if (m.has("lacey")) {
    MapView l(r, m.get("lacey"), "output.lacey", {"cells", "min_particles"});
    if (l.has("cells")) o.lacey.cells = r.cells(l.get("cells"), "output.lacey.cells");
    o.lacey.min_particles = static_cast<int>(l.integer("min_particles", 0, 1000000000, o.lacey.min_particles));
  }
  if (m.has("profile")) {
    MapView p(r, m.get("profile"), "output.profile", {"layers"});
    o.profile_layers = static_cast<int>(p.integer("layers", 1, 1000000000, o.profile_layers));
  }
}

void read_parallel(const Reader& r, const MapView& root, Case& c) {
  if (!root.has("parallel")) return;
  MapView m(r, root.get("parallel"), "parallel", {"rebalance_threshold", "rebalance_every", "rebalance_measure"});
  Parallel& p = c.parallel;
  p.rebalance_threshold = m.number(
      "rebalance_threshold", detail::non_negative("max/mean load; 0 = never, otherwise > 1"), p.rebalance_threshold);
  if (p.rebalance_threshold > 0 && p.rebalance_threshold <= 1.0)
    r.fail(m.get("rebalance_threshold"), "parallel.rebalance_threshold",
           fmt::format("found {}; expected 0 (never) or a max/mean load ratio > 1, e.g. 1.2",
                       detail::fmt_number(p.rebalance_threshold)));
  p.rebalance_every = static_cast<int>(m.integer("rebalance_every", 1, 1000000000, p.rebalance_every));
  if (m.has("rebalance_measure")) {
    const std::string s =
        r.string(m.get("rebalance_measure"), "parallel.rebalance_measure", "valid choices are: time, particles");
    if (s != "time" && s != "particles")
      r.fail(m.get("rebalance_measure"), "parallel.rebalance_measure",
             "found '" + s + "'; valid choices are: time, particles");
    p.rebalance_measure = s;
  }
}

// contact.neighbor_skin: the default from the smallest diameter; an explicit skin must keep a
// drifting particle's coupling stencil inside the two-cell gas halo (the centre may leave its
// owner's cells by skin/2 between migrations; trilinear interpolation reaches one cell
// beyond the centre, the divided volume d_max/2).
void resolve_skin(const Reader& r, const MapView& top, Case& c) {
  double d_min = std::numeric_limits<double>::infinity(), d_max = 0;
  for (const auto& s : c.species) {
    d_min = std::min(d_min, s.diameter);
    d_max = std::max(d_max, s.diameter);
  }
  const bool given = c.contact.neighbor_skin > 0;
  if (!given) c.contact.neighbor_skin = default_skin_fraction * d_min;
  if (!given || !c.gas_used()) return;
  double h = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
    if (c.gas->cells[std::size_t(a)] > 1)
      h = std::min(h, (c.domain.hi[a] - c.domain.lo[a]) / c.gas->cells[std::size_t(a)]);
  const double limit = std::min(2 * h, 4 * h - d_max);
  if (c.contact.neighbor_skin > limit) {
    const YAML::Node contact = top.get("contact");
    r.fail(contact["neighbor_skin"], "contact.neighbor_skin",
           fmt::format("found {} m; with gas cells of {} m and particles up to {} m the skin may be at most {} m "
                       "(min(2 h, 4 h - d_max): a particle drifting skin/2 keeps its coupling stencil in the "
                       "two-cell gas halo); use a smaller skin or coarser gas.cells",
                       detail::fmt_number(c.contact.neighbor_skin), detail::fmt_number(h), detail::fmt_number(d_max),
                       detail::fmt_number(limit)));
  }
}

}  // namespace

Case load_case(const std::string& path, const std::vector<std::string>& sets) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the case file");
  std::stringstream ss;
  ss << in.rdbuf();
  return load_case_text(ss.str(), path, sets);
}

Case load_case_text(const std::string& text, const std::string& path, const std::vector<std::string>& sets) {
  YAML::Node root;
  {
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      throw InputError(fmt::format("{}:{}:{}: YAML syntax error: {}; expected a YAML map of case keys (SPEC.md)", path,
                                   e.mark.line + 1, e.mark.column + 1, e.msg));
    } catch (const YAML::Exception& e) {
      throw InputError(path + ": YAML error: " + e.msg);
    }
  }
  if (root.IsNull() && sets.empty())
    throw InputError(path +
                     ":1:1: the case file is empty; expected a map with at least name, domain, materials, "
                     "species and phases");
  const auto origins = detail::apply_overrides(root, sets, path);
  const Reader r(path, origins);

  const MapView top(r, root, "",
                    {"name", "domain", "materials", "wall_material", "species", "contact", "insertion", "time", "gas",
                     "phases", "output", "parallel"});
  Case c;
  c.source_file = path;
  if (!top.has("name")) top.missing("name", kNameRule);
  c.name = read_name(r, top.get("name"), "name");
  read_domain(r, top, c);
  read_materials(r, top, c);
  read_contact(r, top, c);
  read_insertion_method(r, top, c, path);
  std::vector<bool> count_given;
  read_species(r, top, c, count_given);
  read_time(r, top, c);
  read_gas(r, top, c);
  read_insertion_rest(r, top, c, count_given);
  read_phases(r, top, c);
  resolve_skin(r, top, c);
  read_output(r, top, c);
  read_parallel(r, top, c);
  c.resolved_yaml = detail::resolved_yaml(c);
  return c;
}

}  // namespace ccdm::input
