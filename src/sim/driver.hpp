// sim::Driver: the one object that owns all state of a run (particles, neighbour list,
// partition and exchange, gas and coupling state, outputs, timers) and runs the phases.
#pragma once
#include <mpi.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ccdm/case/case.hpp"
#include "ccdm/core/cell_grid.hpp"
#include "ccdm/coupling/coupling.hpp"
#include "ccdm/dem/contact_forces.hpp"
#include "ccdm/dem/contact_model.hpp"
#include "ccdm/dem/neighbor_list.hpp"
#include "ccdm/dem/walls.hpp"
#include "ccdm/gas/gas_solver.hpp"
#include "ccdm/io/checkpoint.hpp"
#include "ccdm/io/run_files.hpp"
#include "ccdm/io/xdmf.hpp"
#include "ccdm/parallel/cell_halo.hpp"
#include "ccdm/particles/particle_store.hpp"
#include "ccdm/sim/simulation.hpp"
#include "timers.hpp"

namespace ccdm::parallel {
class ParticleExchange;
}

namespace ccdm::sim {

class Driver {
 public:
  Driver(const Case& c, const RunOptions& opts);
  ~Driver();
  Driver(const Driver&) = delete;
  Driver& operator=(const Driver&) = delete;

  int run();

 private:
  void setup();
  void insert_particles();
  void rebuild(bool sort);
  bool rebalance_check(std::vector<ContactHistoryEntry>& history);  // collective; true: repartitioned
  std::vector<double> work_cell_weights(double cell_cost) const;    // collective; needs the current list
  void balance_work_at_setup();                                     // collective
  // Collective: the gas half of a repartition (after the particles moved): the cell halo, gas
  // solver and coupling maps rebuilt on the new partition and the gas state moved to the new
  // owners of its cells, as a checkpoint and restart would (gas_part.cpp).
  void repartition_gas(const std::vector<int>& old_owner);
  void build_gas_on_partition();  // collective: halo_, gas_, local_of_global_, map_ on the current partition
  double particle_imbalance(const std::vector<int>& owner, const std::vector<double>& counts) const;
  // One step; its second half kick stays pending (kick_pending_) until the next step or
  // complete_step(), which the run loop calls before anything reads v or omega.
  void step(const Phase& phase, bool gas_on);
  void complete_step();
  void couple(const Phase& phase);
  void check_health();
  void write_timeseries_row();
  void write_profile(const Phase& phase);
  void write_snapshot();
  void write_checkpoint(const std::string& path, bool last_good);
  void save_last_good();
  void write_run_json(const std::string& status);
  void restore(const std::string& path, bool continue_phases);
  std::string phase_name() const;

  Case c_;
  RunOptions opts_;
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;

  // particles
  ParticleStore store_;
  dem::ContactModel model_;
  dem::Walls walls_;
  dem::NeighborList nlist_;
  dem::ContactStats last_contact_;
  double skin_ = 0, cutoff_ = 0;
  std::array<bool, 3> periodic_{};
  std::int64_t n_global_ = 0;
  long long n_rebuilds_ = 0;
  bool fluid_force_on_ = false;  // false: every owned fluid_force is zero (the integrator skips it)
  // The second half kick of the last step is left pending when nothing reads the velocities
  // before the next step (it is then done in the next step's first-half pass, the same
  // doubles); complete_step() does it at once.
  bool kick_pending_ = false;

  // partition
  CellGrid grid_;
  std::unique_ptr<parallel::ParticleExchange> exchange_;

  // gas and coupling (src/sim/gas_part.cpp); none of it is built without a gas block
  bool gas_enabled_ = false;
  std::unique_ptr<parallel::CellHalo> halo_;
  std::unique_ptr<gas::GasSolver> gas_;
  std::unique_ptr<coupling::Coupling> coupling_;
  coupling::CellMap map_;
  std::vector<int> local_of_global_;
  coupling::CellMoments moments_;
  coupling::CellFields fields_;
  coupling::CellForces forces_;
  std::vector<double> eps_prev_, dmean_prev_;  // previous coupling field (local cells)
  std::vector<double> halo_buffer_;            // all cell moments packed for one halo exchange
  bool have_prev_ = false;
  std::vector<io::GasFieldValues> restored_gas_;
  std::map<std::string, double> restored_scalars_;
  gas::GasState good_gas_;
  std::vector<double> good_eps_prev_, good_dmean_prev_;
  bool good_have_prev_ = false;
  gas::GasStepStats last_gas_;
  long long gas_steps_ = 0, ksp_iterations_ = 0;
  double max_rel_mass_residual_ = 0;
  std::size_t clipped_cells_ = 0;
  coupling::ForceReport last_report_;
  bool petsc_started_ = false;

  void setup_gas();
  void update_cell_fields(bool with_prev);
  double current_pressure_drop();
  io::SnapshotInfo write_gas_fields();
  void gas_checkpoint_fields(std::vector<std::int64_t>& owned_cells, std::vector<io::CellField>& fields,
                             io::SimState& st, bool last_good);
  void save_gas_good();
  void add_gas_run_json(nlohmann::json& j, std::int64_t clipped_cells) const;  // rank 0, not collective
  void record_failure(const std::string& msg) noexcept;  // run.json status failed (not collective)
  nlohmann::json last_run_json_;                         // as last written (rank 0)
  bool failure_recorded_ = false;                        // run.json already says why the run stops
  std::vector<std::vector<double>> ckpt_buffers_;        // storage behind the CellFields of a checkpoint

  // time
  double dt_ = 0;
  long long step_ = 0;
  double time_ = 0;
  int phase_ = 0;
  long long total_steps_ = 0;
  long long ts_every_ = 1, snap_every_ = 0, ckpt_every_ = 0;
  long long health_every_ = 10;
  double overlap_limit_ = 0.1;
  long long inject_nan_step_ = -1;  // CCDM_INJECT_NAN_STEP (robustness tests)

  // outputs
  std::string out_;
  std::unique_ptr<io::TimeseriesWriter> timeseries_;
  std::unique_ptr<io::XdmfSeries> particles_xdmf_, fields_xdmf_;
  long long phase_step_ = 0;    // steps done in the current phase
  bool force_rebuild_ = false;  // rebuild in the next step (it ends with a checkpoint)
  int stop_signal_ = 0;
  bool stop_pending_ = false;                         // SIGTERM/SIGINT seen: checkpoint after the next step and stop
  std::vector<ContactHistoryEntry> pending_history_;  // history restored from a checkpoint
  bool have_pending_history_ = false;
  // last good state (for the checkpoint written on a numerical failure)
  ParticleStore good_store_;
  std::vector<ContactHistoryEntry> good_history_;
  long long good_step_ = -1, good_phase_step_ = 0, good_rebuilds_ = 0;
  int good_phase_ = 0;

  // dynamic load balance (case key `parallel`, run.json `load_balance`)
  struct RebalanceEvent {
    long long step = 0;
    double time_imbalance_before = 0, particle_imbalance_before = 0;
    double particle_imbalance_after = 0;
    double time_imbalance_after = -1;  // from the next check window (-1: none yet)
    double cell_cost = 0;              // METIS weight of a cell besides its particles (gas runs: measured)
    double weighted_imbalance_before = 0, weighted_imbalance_after = 0;  // of the METIS weights
    bool work_weights = false;  // the weights: estimated work (DEM-only, time measure) or particles
  };
  double cpu_compute_ = 0;       // thread CPU s in contact + neighbour + integrate + coupling sweeps (this rank)
  double cpu_window_start_ = 0;  // cpu_compute_ at the last check
  double gas_window_start_ = 0;  // timers_.gas at the last check
  long long lb_checks_ = 0;      // imbalance checks done
  long long repartitions_ = 0;   // repartitions done (restored across restarts)
  long long lb_skipped_ = 0;     // checks above the threshold that kept the partition
  bool lb_check_off_ = false;    // the restart's set-up rebuild makes no check
  double last_time_imbalance_ = 1, last_particle_imbalance_ = 1;  // of the last check
  std::vector<RebalanceEvent> lb_events_;
  // the set-up's partition by estimated work (new runs on several ranks; run.json
  // load_balance.setup): the imbalance of the work weights before / after, and the particles'
  struct SetupBalance {
    bool checked = false, repartitioned = false;
    double work_before = 1, work_after = 1, particles_before = 1, particles_after = 1;
  } setup_balance_;

  // bookkeeping
  Timers timers_;
  double loop_start_ = -1, loop_seconds_ = -1;  // wall seconds of the step loop
  double wall_start_ = 0;
  long long steps_this_run_ = 0;
};

}  // namespace ccdm::sim
