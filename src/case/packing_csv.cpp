// read_packing_csv: the particle file of `insertion: {method: file}` (SPEC.md).
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "ccdm/case/load.hpp"
#include "ccdm/core/error.hpp"
#include "reader.hpp"

namespace ccdm::input {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(trim(cur));
  return out;
}

}  // namespace

std::vector<PackedParticle> read_packing_csv(const std::string& path, const Case& c) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the particle file");
  auto fail = [&](std::size_t line, const std::string& what) {
    throw InputError(fmt::format("{}:{}: {}", path, line, what));
  };
  const std::vector<std::vector<std::string>> layouts{
      {"species", "x", "y", "z"},
      {"species", "x", "y", "z", "vx", "vy", "vz"},
      {"species", "x", "y", "z", "wx", "wy", "wz"},
      {"species", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"},
  };
  std::vector<std::string> species_names;
  for (const auto& s : c.species) species_names.push_back(s.name);

  std::vector<PackedParticle> out;
  std::vector<std::string> header;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto fields = split(t);
    if (header.empty()) {
      for (const auto& l : layouts)
        if (fields == l) header = l;
      if (header.empty()) fail(lineno, "found the header '" + t + "'; expected species,x,y,z[,vx,vy,vz][,wx,wy,wz]");
      continue;
    }
    if (fields.size() != header.size())
      fail(lineno, fmt::format("found {} fields; expected {} ({})", fields.size(), header.size(), trim(line)));
    PackedParticle p;
    bool found = false;
    for (std::size_t i = 0; i < species_names.size(); ++i)
      if (species_names[i] == fields[0]) {
        p.species = static_cast<int>(i);
        found = true;
      }
    if (!found) {
      std::string list;
      for (const auto& s : species_names) list += (list.empty() ? "" : ", ") + s;
      fail(lineno, "species: found '" + fields[0] + "', which is not a species of the case; " +
                       detail::did_you_mean(fields[0], species_names) + "valid choices are: " + list);
    }
    double v[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (std::size_t k = 1; k < fields.size(); ++k) {
      const std::string& f = fields[k];
      char* end = nullptr;
      const double x = std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size() || !std::isfinite(x))
        fail(lineno, header[k] + ": found '" + f + "'; expected a finite number");
      std::size_t slot = k - 1;  // x,y,z -> 0..2, vx.. -> 3..5, wx.. -> 6..8
      if (header[k][0] == 'w') slot = 6 + (k - 1) % 3;
      v[slot] = x;
    }
    p.x = {v[0], v[1], v[2]};
    p.v = {v[3], v[4], v[5]};
    p.omega = {v[6], v[7], v[8]};
    const char* axes[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a)
      if (!(p.x[a] >= c.domain.lo[a] && p.x[a] <= c.domain.hi[a]))
        fail(lineno, fmt::format("{}: found {}, outside the domain [{}, {}]; every particle centre must lie inside "
                                 "the domain",
                                 axes[a], detail::fmt_number(p.x[a]), detail::fmt_number(c.domain.lo[a]),
                                 detail::fmt_number(c.domain.hi[a])));
    out.push_back(p);
  }
  if (header.empty()) fail(lineno == 0 ? 1 : lineno, "the file is empty; expected the header species,x,y,z[,...]");
  return out;
}

}  // namespace ccdm::input
