cmake_minimum_required(VERSION 3.18)
project(hpfvva LANGUAGES C CXX)  # the version: pyproject.toml only; C for FindMPI

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(HPFVVA_BUILD_TESTS "Build the C++ unit tests (googletest, ctest)" OFF)
option(HPFVVA_SANITIZE "Build the core and its tests with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(HPFVVA_SANITIZE)
  # Every UB check aborts (no recovery), float-to-integer overflow included.
  set(HPFVVA_SANITIZER_FLAGS -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
      -fno-omit-frame-pointer)
  add_compile_options(${HPFVVA_SANITIZER_FLAGS})
  add_link_options(${HPFVVA_SANITIZER_FLAGS})
endif()

find_package(Eigen3 3.3 REQUIRED CONFIG)
find_package(SUNDIALS 6 REQUIRED CONFIG)
find_package(CHOLMOD REQUIRED)
find_package(MPI REQUIRED COMPONENTS C CXX)  # Debian's libHYPRE also needs libmpi_cxx
find_package(HYPRE REQUIRED)
find_package(octomap 1.9 REQUIRED CONFIG)  # Debian's liboctomap-dev: OctoMap .bt maps

# The pure C++ core: no Python in here.
add_library(hpfvva_core STATIC
  cpp/src/planner/geometry.cpp
  cpp/src/planner/octomap_io.cpp
  cpp/src/planner/grid.cpp
  cpp/src/planner/cholmod_factor.cpp
  cpp/src/planner/harmonic.cpp
  cpp/src/planner/multigrid.cpp
  cpp/src/planner/field.cpp
  cpp/src/planner/path.cpp
  cpp/src/planner/problem.cpp
  cpp/src/planner/potential.cpp
  cpp/src/planner/planner.cpp
  cpp/src/planner/replanner.cpp
  cpp/src/planner/sensing.cpp
  cpp/src/control/models.cpp
  cpp/src/control/external_model.cpp
  cpp/src/control/reference.cpp
  cpp/src/control/barrier.cpp
  cpp/src/control/vva.cpp
  cpp/src/control/stepper.cpp
  cpp/src/control/sampled.cpp
  cpp/src/control/wind.cpp
  cpp/src/numerics/sundials_kernels.cpp)
target_include_directories(hpfvva_core PUBLIC cpp/include)
target_link_libraries(hpfvva_core PUBLIC
  Eigen3::Eigen CHOLMOD::CHOLMOD HYPRE::HYPRE MPI::MPI_C MPI::MPI_CXX octomap octomath
  SUNDIALS::arkode_shared SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared ${CMAKE_DL_LIBS})
target_compile_options(hpfvva_core PRIVATE -Wall -Wextra)

if(SKBUILD)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core MODULE
    python/bindings/module.cpp
    python/bindings/bind_errors.cpp
    python/bindings/bind_geometry.cpp
    python/bindings/bind_planner.cpp
    python/bindings/bind_sensing.cpp
    python/bindings/bind_models.cpp
    python/bindings/bind_wind.cpp
    python/bindings/bind_control.cpp)
  target_link_libraries(_core PRIVATE hpfvva_core)
  install(TARGETS _core LIBRARY DESTINATION hpfvva)
endif()

if(HPFVVA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(hpfvva_tests
    tests/cpp/test_assembly.cpp
    tests/cpp/test_solver.cpp
    tests/cpp/test_multigrid.cpp
    tests/cpp/test_field.cpp
    tests/cpp/test_geometry.cpp
    tests/cpp/test_octomap.cpp
    tests/cpp/test_path.cpp
    tests/cpp/test_controller.cpp
    tests/cpp/test_wind.cpp
    tests/cpp/test_sensing.cpp
    tests/cpp/test_sundials_kernels.cpp)
  target_link_libraries(hpfvva_tests PRIVATE hpfvva_core GTest::gtest_main)
  include(GoogleTest)
  gtest_discover_tests(hpfvva_tests DISCOVERY_TIMEOUT 60)
  # The distributed solve on two ranks: the test starts them itself (OpenMPI as root needs its two variables;
  # oversubscribe where the machine has fewer slots than ranks).
  add_test(NAME MultigridMpi.TwoRanks
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:hpfvva_tests>
                   --gtest_filter=MultigridMpi.*)
  set_tests_properties(MultigridMpi.TwoRanks PROPERTIES ENVIRONMENT
    "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
endif()
