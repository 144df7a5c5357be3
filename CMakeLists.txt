cmake_minimum_required(VERSION 3.20)
project(hexapilot VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Options. A local `pip install .` is built for this machine (-march=native); set
# HEXAPILOT_NATIVE=OFF for a portable wheel (-O3 stays: it recovers most of the gap).
option(HEXAPILOT_NATIVE "Optimise for the building machine (-march=native)" ON)
option(HEXAPILOT_PYTHON "Build the pybind11 extension hexapilot._core" OFF)
option(HEXAPILOT_TESTS "Build the C++ unit tests (GoogleTest, ctest)" OFF)
option(HEXAPILOT_BENCH "Build the C++ microbenchmarks (Google Benchmark)" OFF)
option(HEXAPILOT_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
include(GNUInstallDirs)

# proxsuite (ProxQP, header-only on Eigen) for the model-predictive washout, used inside
# cpp/src/mpc.cpp only (no public header includes it). Its PyPI wheel ships the headers and the
# CMake package under site-packages/cmeel.prefix: pyproject.toml lists it in the build
# requirements, and here the Python environment's prefix is searched (or give one in
# CMAKE_PREFIX_PATH). Its vectorised component (PROXSUITE_VECTORIZE, on the SIMDe headers of the
# cmeel-simde wheel, also a build requirement) is used: its scratch memory is then aligned to the
# SIMD packets, which together with mpc.cpp's phased_solver makes a solve the same to the bit
# whatever addresses the heap gives. Its package also asks for cereal, for serialisation the dense
# solver does not use: an empty target stands in when cereal is not installed.
find_package(Python COMPONENTS Interpreter QUIET)
if(Python_EXECUTABLE)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c
            "import os, sys; print(next((os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix', 'lib', 'cmake', 'proxsuite'))), ''))"
    OUTPUT_VARIABLE HEXAPILOT_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(HEXAPILOT_CMEEL_PREFIX)
    list(APPEND CMAKE_PREFIX_PATH "${HEXAPILOT_CMEEL_PREFIX}")
  endif()
endif()
find_package(cereal CONFIG QUIET)
if(NOT TARGET cereal::cereal)
  add_library(cereal::cereal INTERFACE IMPORTED)
endif()
find_package(proxsuite 0.8 CONFIG REQUIRED COMPONENTS proxsuite vectorized)

# The core: Eigen and the standard library only, no Python.
add_library(hexapilot_core STATIC
  cpp/src/params.cpp
  cpp/src/preset.cpp
  cpp/src/kinematics.cpp
  cpp/src/dynamics.cpp
  cpp/src/trajectory.cpp
  cpp/src/control.cpp
  cpp/src/adaptive.cpp
  cpp/src/pilot.cpp
  cpp/src/loop.cpp
  cpp/src/batch.cpp
  cpp/src/lanes.cpp
  cpp/src/washout.cpp
  cpp/src/packets.cpp
  cpp/src/udp.cpp
  cpp/src/sequencer.cpp
  cpp/src/adapter.cpp
  cpp/src/vestibular.cpp
  cpp/src/cueing.cpp
  cpp/src/envelope.cpp
  cpp/src/recorder.cpp
  cpp/src/motion_core.cpp
  cpp/src/motion_pipeline.cpp
  cpp/src/motion_computer.cpp
  cpp/src/pipeline.cpp
  cpp/src/mpc.cpp
  cpp/src/motion_mpc.cpp)
# The cueing stages after the platform round every operation as the NumPy and SciPy reference
# does (tests/reference/cueing_reference.py): no fused multiply-adds there, so the vestibular
# filters' slow poles do not accumulate a difference and the compensated sums stay exact.
set_source_files_properties(cpp/src/vestibular.cpp cpp/src/cueing.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_include_directories(hexapilot_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Installed as hexapilot::core (find_package(hexapilot)).
set_target_properties(hexapilot_core PROPERTIES EXPORT_NAME core OUTPUT_NAME hexapilot)
# proxsuite only at build time: header-only, included by cpp/src/mpc.cpp alone, so the installed
# package neither needs nor names it (BUILD_INTERFACE keeps it out of the exported link interface).
target_link_libraries(hexapilot_core PUBLIC Eigen3::Eigen Threads::Threads
                      PRIVATE $<BUILD_INTERFACE:proxsuite::proxsuite-vectorized>)
# -Wno-maybe-uninitialized: GCC 12 false positives inside its own AVX-512 intrinsics headers.
target_compile_options(hexapilot_core PRIVATE -Wall -Wextra -Wpedantic -Werror -Wno-maybe-uninitialized)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  target_compile_options(hexapilot_core PUBLIC -O3)
endif()
if(HEXAPILOT_NATIVE)
  # -mvzeroupper guards libm calls against the AVX/SSE transition penalty (PERFORMANCE.md).
  target_compile_options(hexapilot_core PUBLIC -march=native -mvzeroupper)
endif()
if(HEXAPILOT_SANITIZE)
  target_compile_options(hexapilot_core PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(hexapilot_core PUBLIC -fsanitize=address,undefined)
endif()

# The lane step (docs/throughput.md), compiled once per instruction set whatever
# HEXAPILOT_NATIVE says; lanes.cpp picks one at run time (__builtin_cpu_supports). Only plain
# data crosses between these objects and the rest (cpp/src/lanes_internal.hpp).
set(HEXAPILOT_LANE_WIDTHS 2)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set(HEXAPILOT_LANE_WIDTHS 2 4 8)
  target_compile_definitions(hexapilot_core PRIVATE HEXAPILOT_LANES_X86=1)
endif()
foreach(width IN LISTS HEXAPILOT_LANE_WIDTHS)
  add_library(hexapilot_lanes_w${width} OBJECT cpp/src/lanes_impl.cpp)
  target_compile_definitions(hexapilot_lanes_w${width} PRIVATE HEXAPILOT_LANE_WIDTH=${width})
  target_compile_options(hexapilot_lanes_w${width} PRIVATE -Wall -Wextra -Werror -Wno-maybe-uninitialized
                         -Wno-psabi -fno-math-errno -O3)
  if(HEXAPILOT_SANITIZE)
    target_compile_options(hexapilot_lanes_w${width} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                           -fno-sanitize-recover=all)
  endif()
  target_sources(hexapilot_core PRIVATE $<TARGET_OBJECTS:hexapilot_lanes_w${width}>)
endforeach()
if(TARGET hexapilot_lanes_w8)
  target_compile_options(hexapilot_lanes_w4 PRIVATE -mavx2 -mfma)
  target_compile_options(hexapilot_lanes_w8 PRIVATE -mavx512f -mavx2 -mfma -mprefer-vector-width=512)
endif()

# cmake --install: the core library, its headers and a CMake package, so that a C++ program
# finds it with find_package(hexapilot) and links hexapilot::core (cpp/examples/). The Python
# wheel installs only the extension (scikit-build sets SKBUILD).
if(NOT SKBUILD)
  include(CMakePackageConfigHelpers)
  install(TARGETS hexapilot_core EXPORT hexapilotTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY cpp/include/hexapilot DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT hexapilotTargets NAMESPACE hexapilot:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hexapilot)
  configure_package_config_file(cmake/hexapilotConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/hexapilotConfig.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hexapilot)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hexapilotConfigVersion.cmake
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hexapilotConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/hexapilotConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hexapilot)
endif()

if(HEXAPILOT_PYTHON)
  find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core
    cpp/bindings/module.cpp
    cpp/bindings/bind_platform.cpp
    cpp/bindings/bind_loop.cpp
    cpp/bindings/bind_cueing.cpp
    cpp/bindings/bind_pipeline.cpp
    cpp/bindings/bind_mpc.cpp
    cpp/bindings/bind_adaptive.cpp
    cpp/bindings/bind_online.cpp)
  target_link_libraries(_core PRIVATE hexapilot_core)
  target_compile_definitions(_core PRIVATE HEXAPILOT_VERSION="${SKBUILD_PROJECT_VERSION}")
  install(TARGETS _core DESTINATION hexapilot)
endif()

if(HEXAPILOT_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(hexapilot_tests
    tests/cpp/test_kinematics.cpp
    tests/cpp/test_dynamics.cpp
    tests/cpp/test_loop.cpp
    tests/cpp/test_lanes.cpp
    tests/cpp/test_washout.cpp
    tests/cpp/test_cueing.cpp
    tests/cpp/test_mpc.cpp
    tests/cpp/test_adaptive.cpp
    tests/cpp/test_preset.cpp
    tests/cpp/test_packets.cpp
    tests/cpp/test_sequencer.cpp
    tests/cpp/test_adapter.cpp
    tests/cpp/test_motion_core.cpp
    tests/cpp/test_recorder.cpp
    tests/cpp/test_motion_pipeline.cpp
    tests/cpp/test_motion_mpc.cpp)
  target_link_libraries(hexapilot_tests PRIVATE hexapilot_core GTest::gtest_main)
  include(GoogleTest)
  gtest_discover_tests(hexapilot_tests DISCOVERY_TIMEOUT 120)
  # The allocation test counts every malloc of its process (not under the sanitizers, which
  # own malloc themselves).
  if(NOT HEXAPILOT_SANITIZE)
    add_executable(hexapilot_alloc_tests tests/cpp/test_alloc.cpp)
    target_link_libraries(hexapilot_alloc_tests PRIVATE hexapilot_core GTest::gtest_main
                          -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
    gtest_discover_tests(hexapilot_alloc_tests DISCOVERY_TIMEOUT 120)
    add_executable(hexapilot_alloc_online_tests tests/cpp/test_alloc_online.cpp)
    target_link_libraries(hexapilot_alloc_online_tests PRIVATE hexapilot_core GTest::gtest_main
                          -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
    gtest_discover_tests(hexapilot_alloc_online_tests DISCOVERY_TIMEOUT 120)
  endif()
endif()

if(HEXAPILOT_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(bench_core bench/bench_core.cpp)
  target_link_libraries(bench_core PRIVATE hexapilot_core benchmark::benchmark)
  if(HEXAPILOT_TESTS)
    # Run briefly under ctest so the benchmark cannot rot.
    add_test(NAME bench_core_smoke COMMAND bench_core --benchmark_min_time=0.01)
  endif()
endif()
