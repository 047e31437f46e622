# One library per layer (DESIGN.md). Each layer's folder owns its CMakeLists.txt; the
# dependency direction is enforced by what each library links:
#   core <- case, particles <- dem, gas (never each other) <- coupling <- sim <- app
#   parallel, io: MPI/PETSc/HDF5 adapters; diagnostics: formulas over arrays.
add_library(ccdm_core INTERFACE)
target_link_libraries(ccdm_core INTERFACE ccdm_options)

foreach(layer case particles dem gas coupling parallel io diagnostics sim app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
