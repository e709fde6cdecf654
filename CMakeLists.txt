cmake_minimum_required(VERSION 3.25)
project(batchirl VERSION 0.1.0 LANGUAGES C CXX)

# Release with -O3 by default: the hot paths (network training, env steps) need it.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Eigen needs vector ISA flags to be fast (about 2.4x over plain -O2 here). x86-64-v3 = AVX2 + FMA.
set(BATCHIRL_MARCH "x86-64-v3" CACHE STRING "Value for -march (empty to leave the compiler default)")
option(BATCHIRL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BATCHIRL_BUILD_BENCH "Build the Google Benchmark programs" ON)

# AddressSanitizer + UndefinedBehaviorSanitizer build of the library, CLI and tests (CI runs
# the suite under it: scripts/test). -O1 keeps it fast enough; asserts (Eigen's bounds checks)
# stay on; any UB report aborts the test that caused it.
option(BATCHIRL_SANITIZE "Build with -fsanitize=address,undefined at -O1" OFF)
if(BATCHIRL_SANITIZE)
  set(CMAKE_CXX_FLAGS_RELEASE "-O1 -g1")
  set(BATCHIRL_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                              -fno-omit-frame-pointer)
  add_compile_options(${BATCHIRL_SANITIZE_FLAGS})
  add_link_options(${BATCHIRL_SANITIZE_FLAGS})
endif()
# libFuzzer targets for every reader (fuzz/targets.h; run them with scripts/fuzz). Needs clang;
# the whole build gets coverage instrumentation. Use with BATCHIRL_SANITIZE.
option(BATCHIRL_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(BATCHIRL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "BATCHIRL_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra)
# No floating-point contraction anywhere: environments and numpy-compatible draws must round
# exactly as Gymnasium does. Eigen's kernels use explicit FMA intrinsics, so they keep their speed.
add_compile_options(-ffp-contract=off)
if(BATCHIRL_MARCH)
  add_compile_options(-march=${BATCHIRL_MARCH})
endif()

# Library: every .cc under src/batchirl except tests and the CLI entry point.
file(GLOB_RECURSE BATCHIRL_SOURCES CONFIGURE_DEPENDS src/batchirl/*.cc)
list(FILTER BATCHIRL_SOURCES EXCLUDE REGEX "_test\\.cc$")
list(FILTER BATCHIRL_SOURCES EXCLUDE REGEX "src/batchirl/cli/main\\.cc$")
# MuJoCo (Debian's libmujoco-dev) for the MuJoCo environments (env/reacher.h). Without it they are
# not built and not registered, and their tests skip.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(MUJOCO_LIBRARY mujoco)
if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY)
  set(BATCHIRL_MUJOCO_FOUND ON)
else()
  set(BATCHIRL_MUJOCO_FOUND OFF)
endif()
option(BATCHIRL_WITH_MUJOCO "Build the MuJoCo environments (on when libmujoco-dev is found)"
       ${BATCHIRL_MUJOCO_FOUND})
if(BATCHIRL_WITH_MUJOCO AND NOT BATCHIRL_MUJOCO_FOUND)
  message(FATAL_ERROR "BATCHIRL_WITH_MUJOCO is on but mujoco/mujoco.h or libmujoco was not found "
                      "(apt-get install libmujoco-dev)")
endif()
if(NOT BATCHIRL_WITH_MUJOCO)
  list(FILTER BATCHIRL_SOURCES EXCLUDE REGEX "src/batchirl/env/reacher\\.cc$")
endif()
message(STATUS "MuJoCo environments: ${BATCHIRL_WITH_MUJOCO}")
# Box2D (Debian's libbox2d-dev 2.4.1) for LunarLander-v3 (env/lunar_lander.h); without it the env
# is not built or registered, and its tests skip.
find_package(box2d QUIET CONFIG)
option(BATCHIRL_WITH_BOX2D "Build LunarLander-v3 (on when libbox2d-dev is found)" ${box2d_FOUND})
if(BATCHIRL_WITH_BOX2D AND NOT box2d_FOUND)
  message(FATAL_ERROR "BATCHIRL_WITH_BOX2D is on but Box2D was not found (apt-get install libbox2d-dev)")
endif()
if(NOT BATCHIRL_WITH_BOX2D)
  list(FILTER BATCHIRL_SOURCES EXCLUDE REGEX "src/batchirl/env/lunar_lander\\.cc$")
endif()
message(STATUS "Box2D environments: ${BATCHIRL_WITH_BOX2D}")
add_library(batchirl STATIC ${BATCHIRL_SOURCES})
# Position-independent so that the Python module (python/) can link the same archive; without
# semantic interposition GCC inlines across the library as it does for a PIE build.
set_target_properties(batchirl PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(batchirl PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)

# Open MPI for experiment grids across ranks (mpirun -n K batchirl experiment ...). Only
# exp/mpi_runner.cc uses it; without it every run is local.
find_package(MPI QUIET COMPONENTS C)
option(BATCHIRL_WITH_MPI "Run experiment grids over MPI (on when find_package(MPI) finds it)"
       ${MPI_C_FOUND})
if(BATCHIRL_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  target_link_libraries(batchirl PUBLIC MPI::MPI_C)
  set_source_files_properties(src/batchirl/exp/mpi_runner.cc PROPERTIES
    COMPILE_DEFINITIONS BATCHIRL_WITH_MPI=1)
endif()
target_include_directories(batchirl PUBLIC src ${HDF5_INCLUDE_DIRS})
target_compile_definitions(batchirl PUBLIC ${HDF5_DEFINITIONS})
target_link_libraries(batchirl PUBLIC Eigen3::Eigen ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES}
                      nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt tomlplusplus::tomlplusplus
                      CLI11::CLI11 Threads::Threads)
# BATCHIRL_WITH_MUJOCO=1 only where it is read (the registry and the MuJoCo envs' tests), so that
# turning MuJoCo on or off recompiles those files alone.
if(BATCHIRL_WITH_MUJOCO)
  target_link_libraries(batchirl PUBLIC ${MUJOCO_LIBRARY})
  if(NOT MUJOCO_INCLUDE_DIR IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
    set_source_files_properties(src/batchirl/env/reacher.cc PROPERTIES
      INCLUDE_DIRECTORIES ${MUJOCO_INCLUDE_DIR})
  endif()
  set_source_files_properties(src/batchirl/env/registry.cc src/batchirl/env/registry_test.cc
    src/batchirl/env/reacher_test.cc src/batchirl/il/gmmil_reacher_test.cc
    PROPERTIES COMPILE_DEFINITIONS BATCHIRL_WITH_MUJOCO=1)
endif()
if(BATCHIRL_WITH_BOX2D)
  target_link_libraries(batchirl PUBLIC box2d::box2d)
  set_property(SOURCE src/batchirl/env/registry.cc src/batchirl/env/registry_test.cc
    src/batchirl/env/lunar_lander_test.cc APPEND PROPERTY COMPILE_DEFINITIONS BATCHIRL_WITH_BOX2D=1)
endif()

# Environment code must be bit-exact with Gymnasium: besides no contraction (above), no SLP
# vectorisation (GCC 12 drops the float rounding of adjacent (double)(float)x stores under it).
file(GLOB BATCHIRL_ENV_SOURCES CONFIGURE_DEPENDS src/batchirl/env/*.cc)
set_source_files_properties(${BATCHIRL_ENV_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-fno-tree-slp-vectorize")

# Methods register themselves from static initialisers in their own files (methods/method.h), so
# every consumer links the whole archive: otherwise the linker drops a method nobody names.
set(BATCHIRL_LINK "$<LINK_LIBRARY:WHOLE_ARCHIVE,batchirl>")

add_executable(batchirl_cli src/batchirl/cli/main.cc)
set_target_properties(batchirl_cli PROPERTIES OUTPUT_NAME batchirl)
target_link_libraries(batchirl_cli PRIVATE ${BATCHIRL_LINK})

if(BATCHIRL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB_RECURSE BATCHIRL_TESTS CONFIGURE_DEPENDS src/batchirl/*_test.cc)
  # The fuzz corpora are replayed in the ordinary suite (fuzz/corpus_test.cc).
  add_executable(batchirl_tests ${BATCHIRL_TESTS} fuzz/corpus_test.cc)
  target_link_libraries(batchirl_tests PRIVATE ${BATCHIRL_LINK} GTest::gtest GTest::gtest_main)
  target_include_directories(batchirl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(batchirl_tests PRIVATE
    BATCHIRL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests/data"
    BATCHIRL_FUZZ_REPO="${CMAKE_CURRENT_SOURCE_DIR}"
    BATCHIRL_CLI="$<TARGET_FILE:batchirl_cli>")
  add_dependencies(batchirl_tests batchirl_cli)
  gtest_discover_tests(batchirl_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  # Refactorings change no numbers: smoke grid summary and fixed-seed runs vs recorded outputs.
  add_test(NAME golden_outputs
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/golden/check.sh $<TARGET_FILE:batchirl_cli>
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(golden_outputs PROPERTIES TIMEOUT 600)
  # Library code depends only downward (core → nn/data/env → rl → il/irl → methods/eval → exp → cli).
  add_test(NAME layering COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/layering/check.sh)
endif()

if(BATCHIRL_FUZZ)
  foreach(target d4rl minari csv reference_csv mimic_sepsis model run_json irl_toml grid_toml)
    add_executable(${target}_fuzz fuzz/fuzz_main.cc)
    target_include_directories(${target}_fuzz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${target}_fuzz PRIVATE BATCHIRL_FUZZ_TARGET="${target}"
                               BATCHIRL_FUZZ_REPO="${CMAKE_CURRENT_SOURCE_DIR}")
    target_link_libraries(${target}_fuzz PRIVATE ${BATCHIRL_LINK})
    target_link_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()

# The Python module `batchirl` (python/): on by default where pybind11-dev and Python's headers
# are found. Debian's /usr/bin/python3 is preferred (its numpy and pytest come from
# scripts/install-deps); pass -DPython_EXECUTABLE=... for another interpreter.
option(BATCHIRL_PYTHON "Build the Python module where pybind11 is found" ON)
if(BATCHIRL_PYTHON)
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(Python_FOUND AND pybind11_FOUND)
    message(STATUS "Python module: on (${Python_EXECUTABLE}, pybind11 ${pybind11_VERSION})")
    add_subdirectory(python)
  else()
    message(STATUS "Python module: off (needs pybind11-dev and python3-dev)")
  endif()
endif()

if(BATCHIRL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB BATCHIRL_BENCHES CONFIGURE_DEPENDS bench/*_bench.cc)
  foreach(src ${BATCHIRL_BENCHES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${BATCHIRL_LINK} benchmark::benchmark benchmark::benchmark_main)
  endforeach()
  # Optional LibTorch baseline inside nn_bench, only to measure against; never a dependency.
  option(BATCHIRL_BENCH_TORCH "Add LibTorch baselines to nn_bench if find_package(Torch) succeeds" ON)
  if(BATCHIRL_BENCH_TORCH AND TARGET nn_bench)
    find_package(Torch QUIET)
    if(Torch_FOUND)
      message(STATUS "nn_bench: LibTorch ${Torch_VERSION} baseline enabled")
      target_link_libraries(nn_bench PRIVATE ${TORCH_LIBRARIES})
      target_compile_definitions(nn_bench PRIVATE BATCHIRL_BENCH_TORCH=1)
    endif()
  endif()
endif()
