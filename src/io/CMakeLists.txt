# I/O layer: parallel HDF5 snapshots + XDMF, checkpoint/restart, timeseries.csv, run.json,
# profile CSV. HDF5 and MPI appear only here (and in parallel/solver adapters).
add_library(ccdm_io STATIC snapshot.cpp xdmf.cpp checkpoint.cpp run_files.cpp h5_util.cpp)
target_link_libraries(ccdm_io PUBLIC ccdm_core MPI::MPI_CXX nlohmann_json::nlohmann_json
                      PRIVATE ccdm_hdf5 fmt::fmt)

# Benchmark: cost of a snapshot / checkpoint (tools/bench_io.cpp; not a test).
add_executable(bench_io ${PROJECT_SOURCE_DIR}/tools/bench_io.cpp)
target_link_libraries(bench_io PRIVATE ccdm_io)
