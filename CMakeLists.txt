cmake_minimum_required(VERSION 3.25)

project(
  hyservo
  VERSION 0.6.0
  DESCRIPTION "Simulation and saturated RISE control of valve-controlled hydraulic servo systems"
  LANGUAGES CXX)

option(HYSERVO_BUILD_TESTS "Build the test suite" ON)
option(HYSERVO_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(HYSERVO_BUILD_BENCHMARKS "Build the benchmarks (Google Benchmark)" ON)
option(HYSERVO_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(HYSERVO_BUILD_PYTHON "Build the Python module when pybind11 and numpy are found" ON)

# An instruction set beyond the x86-64 baseline, for every target: the same results bit for bit
# (no contraction: -ffp-contract=off below), faster studies (bench/README.md), and binaries that
# run only on such a processor.
set(HYSERVO_ARCH
    ""
    CACHE STRING "Build for this processor: -march=HYSERVO_ARCH (x86-64-v3, native, ...); empty: the baseline")
if(HYSERVO_ARCH)
  include(CheckCXXCompilerFlag)
  unset(HYSERVO_ARCH_ACCEPTED CACHE)
  check_cxx_compiler_flag("-march=${HYSERVO_ARCH}" HYSERVO_ARCH_ACCEPTED)
  if(NOT HYSERVO_ARCH_ACCEPTED)
    message(FATAL_ERROR "HYSERVO_ARCH = '${HYSERVO_ARCH}': ${CMAKE_CXX_COMPILER} does not accept "
                        "-march=${HYSERVO_ARCH} (expected an -march value such as x86-64-v3 or native)")
  endif()
  add_compile_options("-march=${HYSERVO_ARCH}")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

include(GNUInstallDirs)

find_package(tomlplusplus 3 REQUIRED)
# toml++ as headers only, compiled into the core: no libtomlplusplus at run time (an FMU carries
# the core), and one build for every standard library (Debian's libtomlplusplus.so is libstdc++'s).
add_library(hyservo_toml INTERFACE)
get_target_property(hyservo_toml_includes tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(hyservo_toml SYSTEM INTERFACE ${hyservo_toml_includes})
target_compile_definitions(hyservo_toml INTERFACE TOML_HEADER_ONLY=1)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# NLopt: the gain tuner's optimiser (COBYLA); Debian libnlopt-dev + libnlopt-cxx-dev (nlopt.hpp).
find_package(NLopt 2.7 REQUIRED CONFIG)
# libmatio: MATLAB .mat output (`run --format mat`); Debian libmatio-dev ships a pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio>=1.5)
# libzip: the .fmu archives of `hyservo export-fmu`; Debian libzip-dev.
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip>=1.7)

# Warnings for our own targets only (not exported to consumers).
add_library(hyservo_warnings INTERFACE)
target_compile_options(hyservo_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
# The library and the CLI also check implicit numeric conversions (tests do not: index-to-time
# arithmetic is everywhere there).
set(HYSERVO_STRICT_WARNINGS -Wconversion -Wno-sign-conversion)
if(HYSERVO_WARNINGS_AS_ERRORS)
  target_compile_options(hyservo_warnings INTERFACE -Werror)
endif()

# The built-in default scenario is scenarios/consistent-case1.toml, compiled in.
set(HYSERVO_DEFAULT_SCENARIO "${PROJECT_SOURCE_DIR}/scenarios/consistent-case1.toml")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${HYSERVO_DEFAULT_SCENARIO}")
file(READ "${HYSERVO_DEFAULT_SCENARIO}" HYSERVO_DEFAULT_SCENARIO_TEXT)
configure_file(cmake/default_scenario.cpp.in "${PROJECT_BINARY_DIR}/generated/default_scenario.cpp"
               @ONLY)

find_package(Threads REQUIRED)

configure_file(cmake/version.hpp.in "${PROJECT_BINARY_DIR}/generated/include/hyservo/core/version.hpp"
               @ONLY)

# Two shared libraries, one registry. libhyservo_core: the laws, the plants, the loop, scenario
# files and the paper's checks, with no library behind it but the C++ runtime (toml++ is compiled
# in as headers, Eigen and nlohmann-json are headers): what an FMU carries. libhyservo: the studies
# (NLopt), .mat files (matio), FMU archives (libzip), results folders and the C interface, over
# the core. The CLI, the tests, plugins (--plugin) and bindings link libhyservo and so see the
# core's one registry of controllers and plants; every registration in it runs when it is loaded.
add_library(
  hyservo_core SHARED
  src/bindings/fmu_variables.cpp
  src/control/adrc.cpp
  src/control/arc.cpp
  src/control/bound.cpp
  src/control/pid.cpp
  src/control/rise.cpp
  src/control/rise_aw.cpp
  src/control/srise.cpp
  src/control/srise_design.cpp
  src/core/disturbance.cpp
  src/core/fields.cpp
  src/core/input_file.cpp
  src/core/interrupt.cpp
  src/core/parameters.cpp
  src/core/random.cpp
  src/core/trajectory.cpp
  src/core/trajectory_shapes.cpp
  src/core/sampled_trajectory.cpp
  src/engine/metrics.cpp
  src/engine/plants.cpp
  src/engine/simulator.cpp
  src/engine/together.cpp
  src/io/json_input.cpp
  src/io/output.cpp
  src/io/output_files.cpp
  src/model/actuation.cpp
  src/model/plant.cpp
  src/model/single_rod.cpp
  src/registry.cpp
  src/scenario/data_file.cpp
  src/scenario/document.cpp
  src/scenario/scenario.cpp
  src/scenario/plausibility.cpp
  src/scenario/setup.cpp
  src/scenario/tables.cpp
  src/scenario/trajectory_table.cpp
  src/scenario/toml_code_points.cpp
  src/scenario/toml_prescan.cpp
  src/scenario/toml_reader.cpp
  src/theory/loop.cpp
  src/theory/claims.cpp
  src/theory/text.cpp
  src/theory/theory.cpp
  "${PROJECT_BINARY_DIR}/generated/default_scenario.cpp")
add_library(hyservo::core ALIAS hyservo_core)
add_library(
  hyservo SHARED
  src/bindings/c_api.cpp
  src/bindings/fmu_export.cpp
  src/bindings/fmu_units.cpp
  src/io/mat_output.cpp
  src/io/results_folder.cpp
  src/io/run.cpp
  src/io/table_rows.cpp
  src/studies/batch.cpp
  src/studies/benchmark/run.cpp
  src/studies/benchmark/scorecard.cpp
  src/studies/benchmark/suite.cpp
  src/studies/excitation.cpp
  src/studies/frequency_response.cpp
  src/studies/frequency_response_output.cpp
  src/studies/identify.cpp
  src/studies/identify_log.cpp
  src/studies/identify_output.cpp
  src/studies/identify_plant.cpp
  src/studies/identify_results.cpp
  src/studies/montecarlo/memory.cpp
  src/studies/montecarlo/merge.cpp
  src/studies/montecarlo/partial.cpp
  src/studies/montecarlo/run.cpp
  src/studies/montecarlo/study.cpp
  src/studies/montecarlo/summary.cpp
  src/studies/tune/report.cpp
  src/studies/tune/scenario.cpp
  src/studies/tune/tune.cpp)
add_library(hyservo::hyservo ALIAS hyservo)
target_include_directories(
  hyservo_core PUBLIC "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>"
                      "$<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated/include>"
                      "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>"
  # The library's private headers, by their folder: "scenario/toml_reader.hpp".
  PRIVATE "${PROJECT_SOURCE_DIR}/src")
target_include_directories(hyservo PRIVATE "${PROJECT_SOURCE_DIR}/src")
target_compile_features(hyservo_core PUBLIC cxx_std_20)
target_link_libraries(
  hyservo_core
  PUBLIC nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE hyservo_toml Eigen3::Eigen "$<BUILD_INTERFACE:hyservo_warnings>")
target_link_libraries(
  hyservo
  PUBLIC hyservo_core
  PRIVATE hyservo_toml Eigen3::Eigen NLopt::nlopt PkgConfig::MATIO PkgConfig::LIBZIP
          "$<BUILD_INTERFACE:hyservo_warnings>")
foreach(lib IN ITEMS hyservo_core hyservo)
  # -fno-semantic-interposition: calls inside a library bind locally, as in a static one.
  target_compile_options(${lib} PRIVATE ${HYSERVO_STRICT_WARNINGS} -fno-semantic-interposition)
  # Every symbol a library uses is its own or a library's it links: the core stands alone
  # (not under the sanitizers, whose runtime only the executables link).
  if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
    target_link_options(${lib} PRIVATE "LINKER:--no-undefined")
  endif()
  set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON VERSION ${PROJECT_VERSION}
                                          SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
endforeach()
# No fused multiply-add contraction, for the library and for every target that compiles its
# headers (the closed loop, the lanes and a plugin's plant are templates): a · b + c is then two
# roundings on every processor and compiler, so that simulate(), the lanes of simulate_together()
# and a build for a processor with FMA (-march=native, clang's default -ffp-contract=on) give the
# same numbers bit for bit. On the x86-64 baseline, which has no FMA, nothing changes.
target_compile_options(hyservo_core PUBLIC -ffp-contract=off)
# Eigen (srise_design.cpp only: Λ's eigenvalues) picks its vector code by the instruction set, and
# its sums then run in another order: on x86-64 that file stays on the baseline whatever
# HYSERVO_ARCH, so that λ_min and the other design numbers stay the baseline's bit for bit too.
if(HYSERVO_ARCH)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
    # Compiled on its own in a unity build too (one batch has one set of options).
    set_source_files_properties(
      src/control/srise_design.cpp PROPERTIES COMPILE_OPTIONS "-march=x86-64;-mtune=generic"
                                              SKIP_UNITY_BUILD_INCLUSION ON)
  else()
    message(WARNING "HYSERVO_ARCH on ${CMAKE_SYSTEM_PROCESSOR}: the theory checks' linear algebra "
                    "(Eigen) is built for it too, and may differ from a baseline build in its last bits")
  endif()
endif()
# The installed tool finds the installed library beside it.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_executable(hyservo_cli apps/main.cpp apps/study_commands.cpp apps/tune_command.cpp
                           apps/list_commands.cpp apps/tool_commands.cpp apps/fmu_command.cpp
                           apps/batch_command.cpp apps/freqresp_command.cpp apps/reader_commands.cpp
                           apps/identify_command.cpp apps/completion_command.cpp
                           apps/signals.cpp apps/run_command.cpp
                           apps/progress_reporter.cpp apps/help_command.cpp
                           apps/plausibility_report.cpp apps/benchmark_command.cpp)
set_target_properties(hyservo_cli PROPERTIES OUTPUT_NAME hyservo)
target_link_libraries(hyservo_cli PRIVATE hyservo::hyservo CLI11::CLI11 hyservo_warnings)
target_compile_options(hyservo_cli PRIVATE ${HYSERVO_STRICT_WARNINGS})
target_compile_definitions(hyservo_cli PRIVATE HYSERVO_SOURCE_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")

# The FMU binary (src/bindings/fmu/): what `hyservo export-fmu` puts into an FMU's binaries/linux64/, with
# the library beside it (hence the RPATH $ORIGIN, in the build tree too: it is only ever loaded
# from inside an FMU). Installed into <libdir>/hyservo/, where export-fmu finds it.
add_library(hyservo_fmu MODULE src/bindings/fmu/fmi2_functions.cpp src/bindings/fmu/instance.cpp)
target_link_libraries(hyservo_fmu PRIVATE hyservo::core hyservo_warnings)
if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
  target_link_options(hyservo_fmu PRIVATE "LINKER:--no-undefined")
endif()
target_compile_options(hyservo_fmu PRIVATE ${HYSERVO_STRICT_WARNINGS})
set_target_properties(
  hyservo_fmu
  PROPERTIES PREFIX ""
             LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/fmu"
             CXX_VISIBILITY_PRESET hidden
             BUILD_WITH_INSTALL_RPATH ON
             INSTALL_RPATH "$ORIGIN")
add_dependencies(hyservo_cli hyservo_fmu)
install(TARGETS hyservo_fmu LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}/hyservo")

# The completion scripts and the man page, generated from the command line's definition by the
# tool itself (apps/completion_command.cpp) and installed where bash-completion, zsh and man look.
set(HYSERVO_CLI_SHARE "${PROJECT_BINARY_DIR}/share")
set(HYSERVO_CLI_GENERATED "${HYSERVO_CLI_SHARE}/bash-completion/completions/hyservo"
                          "${HYSERVO_CLI_SHARE}/zsh/vendor-completions/_hyservo"
                          "${HYSERVO_CLI_SHARE}/man/man1/hyservo.1")
add_custom_command(
  OUTPUT ${HYSERVO_CLI_GENERATED}
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${HYSERVO_CLI_SHARE}/bash-completion/completions"
          "${HYSERVO_CLI_SHARE}/zsh/vendor-completions" "${HYSERVO_CLI_SHARE}/man/man1"
  COMMAND sh -c "\"$1\" completion bash > \"$2\" && \"$1\" completion zsh > \"$3\" && \"$1\" manpage > \"$4\""
          sh $<TARGET_FILE:hyservo_cli> ${HYSERVO_CLI_GENERATED}
  DEPENDS hyservo_cli
  COMMENT "hyservo: completion scripts and man page"
  VERBATIM)
add_custom_target(hyservo_cli_share ALL DEPENDS ${HYSERVO_CLI_GENERATED})

include(cmake/install-rules.cmake)
include(cmake/package-rules.cmake)

if(HYSERVO_BUILD_TESTS)
  enable_testing()
endif()

# The Python module (python/), whenever pybind11 and numpy are there (Debian: pybind11-dev,
# python3-numpy, python3-dev).
# HYSERVO_REQUIRE_PYTHON (the pip build sets it) makes a missing part an error instead.
option(HYSERVO_REQUIRE_PYTHON "Fail when the Python module cannot be built" OFF)
set(HYSERVO_HAVE_PYTHON OFF)
if(HYSERVO_BUILD_PYTHON)
  find_package(Python3 3.9 COMPONENTS Interpreter Development.Module NumPy)
  set(hyservo_python_missing "")
  if(NOT Python3_Interpreter_FOUND)
    set(hyservo_python_missing "no Python 3 interpreter was found (apt-get install python3)")
  elseif(NOT Python3_Development.Module_FOUND)
    set(hyservo_python_missing
        "${Python3_EXECUTABLE} has no development headers (apt-get install python3-dev)")
  elseif(NOT Python3_NumPy_FOUND)
    set(hyservo_python_missing
        "${Python3_EXECUTABLE} cannot import numpy (apt-get install python3-numpy, or pass -DPython3_EXECUTABLE=/usr/bin/python3)")
  else()
    find_package(pybind11 2.6 CONFIG)
    if(NOT pybind11_FOUND)
      set(hyservo_python_missing "pybind11's CMake package was not found (apt-get install pybind11-dev)")
    endif()
  endif()
  if(hyservo_python_missing STREQUAL "")
    set(HYSERVO_HAVE_PYTHON ON)
    add_subdirectory(python)
  elseif(HYSERVO_REQUIRE_PYTHON)
    message(FATAL_ERROR "hyservo: cannot build the Python module: ${hyservo_python_missing}")
  else()
    message(WARNING "hyservo: no Python module: ${hyservo_python_missing} "
                    "(-DHYSERVO_BUILD_PYTHON=OFF builds without it and says nothing)")
  endif()
endif()

if(HYSERVO_BUILD_TESTS)
  add_subdirectory(tests)
endif()

if(HYSERVO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(HYSERVO_BUILD_FUZZERS)
  foreach(target IN ITEMS fuzz_scenario fuzz_run fuzz_partial fuzz_python_entry)
    add_executable(${target} tests/fuzz/${target}.cpp)
    target_link_libraries(${target} PRIVATE hyservo::hyservo)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
  # The FMU's FMI functions linked in, called in fuzzed order (tests/fuzz/fuzz_fmu.cpp).
  add_executable(fuzz_fmu tests/fuzz/fuzz_fmu.cpp src/bindings/fmu/fmi2_functions.cpp
                          src/bindings/fmu/instance.cpp)
  target_link_libraries(fuzz_fmu PRIVATE hyservo::hyservo)
  target_compile_definitions(fuzz_fmu PRIVATE HYSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(fuzz_fmu PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_fmu PRIVATE -fsanitize=fuzzer)
endif()
