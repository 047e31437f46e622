# The driver sees every layer (DESIGN.md).
add_library(ccdm_sim STATIC simulation.cpp gas_part.cpp progress.cpp)
target_link_libraries(ccdm_sim PUBLIC ccdm_core
  PRIVATE ccdm_case ccdm_dem ccdm_parallel ccdm_cell_halo ccdm_gas ccdm_coupling ccdm_io ccdm_diagnostics
          fmt::fmt MPI::MPI_CXX nlohmann_json::nlohmann_json)
target_compile_definitions(ccdm_sim PRIVATE CCDM_VERSION="${PROJECT_VERSION}")
add_dependencies(ccdm_sim ccdm_git_revision)
target_include_directories(ccdm_sim PRIVATE ${PROJECT_BINARY_DIR}/generated)
