// Run-folder text files: timeseries.csv (header, rows, NaN as empty, exact doubles, restart
// truncation + append), run.json (SPEC keys, valid JSON, atomic), profile_<phase>.csv.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "ccdm/core/error.hpp"
#include "ccdm/io/run_files.hpp"

using namespace ccdm;

namespace {
std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> l;
  for (std::string s; std::getline(in, s);) l.push_back(s);
  return l;
}
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> r;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      r.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  r.push_back(cur);
  return r;
}
const double qnan = std::numeric_limits<double>::quiet_NaN();
io::TimeseriesRow row(double t, std::int64_t step) {
  return {t, step, "fluidize", 25000, 1.0 / 3.0, 0.0123, t > 0.001 ? 1084.25 : qnan, qnan, {0.01, 0.02}, {1.1, qnan}};
}
}  // namespace

TEST(IoRunFiles, TimeseriesColumnsAndEmptyCells) {
  const std::string path = "io_run_files_timeseries.csv";
  {
    io::TimeseriesWriter w(path, {"flotsam", "jetsam"});
    w.write(row(0.0, 0));
    w.write(row(0.001, 400));
    // flushed after each row: readable while the writer is open
    EXPECT_EQ(lines_of(path).size(), 3u);
    w.write(row(0.002, 800));
  }
  const auto l = lines_of(path);
  ASSERT_EQ(l.size(), 4u);
  EXPECT_EQ(l[0],
            "time,step,phase,n_particles,kinetic_energy,max_overlap_ratio,pressure_drop,lacey_index,"
            "mean_z_flotsam,fz_fluid_over_weight_flotsam,mean_z_jetsam,fz_fluid_over_weight_jetsam");
  const auto c = split(l[3]);
  ASSERT_EQ(c.size(), 12u);
  EXPECT_EQ(std::stod(c[0]), 0.002);
  EXPECT_EQ(c[1], "800");
  EXPECT_EQ(c[2], "fluidize");
  EXPECT_EQ(c[3], "25000");
  EXPECT_EQ(std::stod(c[4]), 1.0 / 3.0);  // exact round trip
  EXPECT_EQ(std::stod(c[6]), 1084.25);
  EXPECT_EQ(c[7], "");  // NaN lacey
  EXPECT_EQ(c[11], "");
  EXPECT_EQ(split(l[1])[6], "");  // NaN pressure drop
  // wrong number of species values
  io::TimeseriesWriter w2("io_run_files_ts2.csv", {"a"});
  EXPECT_THROW(w2.write(row(0, 0)), Error);
}

TEST(IoRunFiles, TimeseriesRestartTruncatesAndAppends) {
  const std::string path = "io_run_files_restart.csv";
  {
    io::TimeseriesWriter w(path, {"flotsam", "jetsam"});
    for (int k = 0; k <= 5; ++k) w.write(row(0.001 * k, 400 * k));
  }
  {
    std::ofstream(path, std::ios::app) << "0.00";  // a torn last line, as after a crash
  }
  {
    io::TimeseriesWriter w(path, {"flotsam", "jetsam"}, 0.003);  // restart from t = 0.003
    w.write(row(0.004, 1600));
  }
  const auto l = lines_of(path);
  ASSERT_EQ(l.size(), 1u + 4u + 1u);  // header, t = 0..0.003, then the new row
  EXPECT_EQ(std::stod(split(l[4])[0]), 0.003);
  EXPECT_EQ(split(l[5])[1], "1600");
  EXPECT_THROW(io::TimeseriesWriter(path, {"other"}, 0.003), Error);  // header mismatch
  std::filesystem::remove("io_run_files_new.csv");
  io::TimeseriesWriter fresh("io_run_files_new.csv", {"a"}, 1.0);  // no file yet: new
  EXPECT_EQ(lines_of("io_run_files_new.csv").size(), 1u);
}

TEST(IoRunFiles, RunJsonHasTheSpecKeys) {
  io::RunInfo info;
  info.version = "0.1.0";
  info.git_revision = "abc";
  info.ranks = 2;
  info.resolved_case = "name: x\n";
  info.status = "completed";
  info.steps = 1000;
  info.simulated_time = 0.0025;
  info.wall_seconds = 1.5;
  info.particle_steps_per_second = 1.6e7;
  info.timers.contact = 0.5;
  info.timers.output = 0.01;
  auto j = io::make_run_json(info);
  j["extra"] = 1;
  io::write_run_json("io_run_files_run.json", j);
  EXPECT_FALSE(std::filesystem::exists("io_run_files_run.json.tmp"));
  std::ifstream in("io_run_files_run.json");
  const auto r = nlohmann::json::parse(in);
  for (const char* k : {"version", "git_revision", "ranks", "case", "status", "steps", "simulated_time", "wall_seconds",
                        "particle_steps_per_second", "timers"})
    EXPECT_TRUE(r.contains(k)) << k;
  for (const char* k : {"contact", "neighbor", "integrate", "gas", "coupling", "comm", "output"})
    EXPECT_TRUE(r["timers"].contains(k)) << k;
  EXPECT_EQ(r["ranks"], 2);
  EXPECT_EQ(r["status"], "completed");
  EXPECT_EQ(r["timers"]["contact"], 0.5);
  EXPECT_EQ(r["case"], "name: x\n");
  EXPECT_EQ(r["extra"], 1);
}

TEST(IoRunFiles, ProfileCsv) {
  const std::vector<std::string> sp{"flotsam", "jetsam"};
  const std::vector<double> z{0.0, 0.01, 0.02};
  const std::vector<double> count{3, 1, 0, 0};
  const std::vector<double> mf{0.25, 0.75, qnan, qnan};
  io::write_profile_csv("io_run_files_profile.csv", sp, z, count, mf);
  const auto l = lines_of("io_run_files_profile.csv");
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[0], "z_lo,z_hi,count_flotsam,mass_fraction_flotsam,count_jetsam,mass_fraction_jetsam");
  EXPECT_EQ(l[1], "0,0.01,3,0.25,1,0.75");
  EXPECT_EQ(l[2], "0.01,0.02,0,,0,");
  EXPECT_THROW(io::write_profile_csv("io_run_files_profile.csv", sp, z, count, std::vector<double>{1}), Error);
}
