// The small text files of the run folder (SPEC.md): timeseries.csv (TimeseriesWriter),
// run.json (make_run_json + write_run_json) and profile_<phase>.csv (write_profile_csv).
// All serial: call on rank 0 only.
#pragma once
#include <cstdint>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ccdm::io {

// One row of timeseries.csv. NaN values are written as empty cells (e.g. pressure_drop while
// gas is off, lacey_index with one species).
struct TimeseriesRow {
  double time = 0;
  std::int64_t step = 0;
  std::string phase;
  std::int64_t n_particles = 0;
  double kinetic_energy = 0;
  double max_overlap_ratio = 0;
  double pressure_drop = 0;
  double lacey_index = 0;
  std::vector<double> mean_z;                // per species
  std::vector<double> fz_fluid_over_weight;  // per species
};

// Writes the header, then one row per call, flushed after every row. Columns:
// time,step,phase,n_particles,kinetic_energy,max_overlap_ratio,pressure_drop,lacey_index,
// then for each species mean_z_<s>,fz_fluid_over_weight_<s>. Doubles are written in the
// shortest form that reads back exactly.
class TimeseriesWriter {
 public:
  // New file (truncates).
  TimeseriesWriter(const std::string& path, std::vector<std::string> species_names);
  // Restart: keep the header and the rows with time <= restart_time of an existing file (the
  // header must match), drop later rows, then append. A missing file is started anew.
  TimeseriesWriter(const std::string& path, std::vector<std::string> species_names, double restart_time);

  void write(const TimeseriesRow& row);
  std::string header() const;

 private:
  std::string path_;
  std::vector<std::string> species_;
  std::ofstream out_;
};

// Wall seconds per part (SPEC run.json `timers`).
struct RunTimers {
  double contact = 0, neighbor = 0, integrate = 0, gas = 0, coupling = 0, comm = 0, output = 0;
};
struct RunInfo {
  std::string version;
  std::string git_revision;
  int ranks = 1;
  nlohmann::json resolved_case;  // the resolved case (a YAML string or a JSON object)
  std::string status;            // "completed", "running", or "failed: <message>"
  std::int64_t steps = 0;
  double simulated_time = 0;  // s
  double wall_seconds = 0;
  double particle_steps_per_second = 0;
  RunTimers timers;
};
// The run.json document of SPEC.md (keys: version, git_revision, ranks, case, status, steps,
// simulated_time, wall_seconds, particle_steps_per_second, timers{...}). Add more keys to the
// returned object as needed.
nlohmann::json make_run_json(const RunInfo& info);
// Write `j` (indented) to path via `<path>.tmp` + rename.
// Written via PATH.tmp<tmp_tag> + rename (a rank other than 0 recording its own failure passes
// its rank, so its temporary file never collides with rank 0's).
void write_run_json(const std::string& path, const nlohmann::json& j, const std::string& tmp_tag = "");

// profile_<phase>.csv: one row per layer: z_lo,z_hi, then for each species
// count_<s>,mass_fraction_<s>. z_edges has layers + 1 entries; count and mass_fraction are
// [layer * n_species + s] (the layout of diagnostics::Profile). Written via tmp + rename.
void write_profile_csv(const std::string& path, std::span<const std::string> species_names,
                       std::span<const double> z_edges, std::span<const double> count,
                       std::span<const double> mass_fraction);

// True once an HDF5 file write of this process failed (a full disk: src/app/main.cpp then
// skips MPI_Finalize, whose HDF5 clean-up would close the failed file again and crash).
// Failed reads do not count: their handles are closed as the error unwinds.
bool hdf5_failed();

}  // namespace ccdm::io
