add_library(ccdm_sim STATIC simulation.cpp)
target_link_libraries(ccdm_sim PUBLIC ccdm_core)
