// timeseries.csv, run.json, profile_<phase>.csv (see run_files.hpp).
#include "ccdm/io/run_files.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "ccdm/core/error.hpp"

namespace ccdm::io {

namespace fs = std::filesystem;

namespace {
// Shortest exact form; NaN/Inf as an empty cell.
std::string cell(double v) { return std::isfinite(v) ? fmt::format("{}", v) : std::string(); }

// A CSV field: quoted when it holds a comma, quote or newline (RFC 4180).
std::string csv_text(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// The message of a failed write: the file, the system's reason (errno of the failed call).
std::string write_error(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno) +
         " (a full disk or a quota? the outputs written before are untouched; free space, then continue with "
         "--restart from the last checkpoint)";
}

void write_file_atomic(const std::string& path, const std::string& text, const std::string& tmp_tag = "") {
  const std::string tmp = path + ".tmp" + tmp_tag;
  {
    std::ofstream out(tmp, std::ios::trunc);
    CCDM_CHECK(out.good(), write_error("cannot write", tmp));
    out << text;
    out.flush();
    CCDM_CHECK(out.good(), write_error("cannot write", tmp));
  }
  fs::rename(tmp, path);
}
}  // namespace

TimeseriesWriter::TimeseriesWriter(const std::string& path, std::vector<std::string> species_names)
    : path_(path), species_(std::move(species_names)) {
  out_.open(path_, std::ios::trunc);
  CCDM_CHECK(out_.good(), "cannot write " + path_);
  out_ << header() << '\n';
  out_.flush();
}

TimeseriesWriter::TimeseriesWriter(const std::string& path, std::vector<std::string> species_names, double restart_time)
    : path_(path), species_(std::move(species_names)) {
  std::string kept = header() + '\n';
  if (fs::exists(path_)) {
    std::ifstream in(path_);
    std::string line;
    std::getline(in, line);
    CCDM_CHECK(line == header(), path_ + ": the header does not match this case's species; cannot append");
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const std::string t = line.substr(0, line.find(','));
      double time = 0;
      try {
        time = std::stod(t);
      } catch (const std::exception&) {
        break;  // a torn last line after a crash
      }
      if (time > restart_time) break;  // rows are in time order
      kept += line + '\n';
    }
  }
  write_file_atomic(path_, kept);
  out_.open(path_, std::ios::app);
  CCDM_CHECK(out_.good(), write_error("cannot append to", path_));
}

std::string TimeseriesWriter::header() const {
  std::string h = "time,step,phase,n_particles,kinetic_energy,max_overlap_ratio,pressure_drop,lacey_index";
  for (const auto& s : species_) h += ",mean_z_" + s + ",fz_fluid_over_weight_" + s;
  return h;
}

void TimeseriesWriter::write(const TimeseriesRow& r) {
  CCDM_CHECK(r.mean_z.size() == species_.size() && r.fz_fluid_over_weight.size() == species_.size(),
             "timeseries row: one value per species expected");
  std::string line =
      fmt::format("{},{},{},{},{},{},{},{}", cell(r.time), r.step, csv_text(r.phase), r.n_particles,
                  cell(r.kinetic_energy), cell(r.max_overlap_ratio), cell(r.pressure_drop), cell(r.lacey_index));
  for (std::size_t s = 0; s < species_.size(); ++s)
    line.append(",").append(cell(r.mean_z[s])).append(",").append(cell(r.fz_fluid_over_weight[s]));
  out_ << line << '\n';
  out_.flush();
  CCDM_CHECK(out_.good(), write_error("cannot write", path_));
}

nlohmann::json make_run_json(const RunInfo& i) {
  nlohmann::json j;
  j["version"] = i.version;
  j["git_revision"] = i.git_revision;
  j["ranks"] = i.ranks;
  j["case"] = i.resolved_case;
  j["status"] = i.status;
  j["steps"] = i.steps;
  j["simulated_time"] = i.simulated_time;
  j["wall_seconds"] = i.wall_seconds;
  j["particle_steps_per_second"] = i.particle_steps_per_second;
  j["timers"] = {{"contact", i.timers.contact}, {"neighbor", i.timers.neighbor}, {"integrate", i.timers.integrate},
                 {"gas", i.timers.gas},         {"coupling", i.timers.coupling}, {"comm", i.timers.comm},
                 {"output", i.timers.output}};
  return j;
}

void write_run_json(const std::string& path, const nlohmann::json& j, const std::string& tmp_tag) {
  write_file_atomic(path, j.dump(2) + "\n", tmp_tag);
}

void write_profile_csv(const std::string& path, std::span<const std::string> species, std::span<const double> z_edges,
                       std::span<const double> count, std::span<const double> mass_fraction) {
  const std::size_t ns = species.size();
  CCDM_CHECK(!z_edges.empty(), "profile: no layer edges");
  const std::size_t layers = z_edges.size() - 1;
  CCDM_CHECK(count.size() == layers * ns && mass_fraction.size() == layers * ns, "profile: wrong sizes");
  std::string t = "z_lo,z_hi";
  for (const auto& s : species) t += ",count_" + s + ",mass_fraction_" + s;
  t += '\n';
  for (std::size_t l = 0; l < layers; ++l) {
    t.append(cell(z_edges[l])).append(",").append(cell(z_edges[l + 1]));
    for (std::size_t s = 0; s < ns; ++s)
      t.append(",").append(cell(count[l * ns + s])).append(",").append(cell(mass_fraction[l * ns + s]));
    t += '\n';
  }
  write_file_atomic(path, t);
}

}  // namespace ccdm::io
