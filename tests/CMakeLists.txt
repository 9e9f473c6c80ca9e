find_package(GTest REQUIRED)
include(GoogleTest)

# Each test is one file (a unity build would only #include it once more, and GCC then warns that
# its fixtures in an anonymous namespace are used from the included file).
set(CMAKE_UNITY_BUILD OFF)

option(HYSERVO_SANITIZED "The build uses sanitizers (the malloc-counting guard is then skipped)" OFF)

add_library(hyservo_test_support STATIC malloc_counter.cpp)
target_include_directories(hyservo_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(hyservo_test_support PUBLIC hyservo::hyservo GTest::gtest)
if(HYSERVO_SANITIZED)
  target_compile_definitions(hyservo_test_support PUBLIC HYSERVO_SANITIZED=1)
endif()

set(HYSERVO_TESTS
    test_parameters
    test_plant
    test_trajectory
    test_trajectory_shapes
    test_data_files
    test_step_response
    test_frequency_response
    test_identify
    test_excitation
    test_disturbance
    test_controller
    test_simulator
    test_simulation_config
    test_saturation
    test_open_loop
    test_scenario
    test_toml_text
    test_reference_traces
    test_theory
    test_claims
    test_batch
    test_benchmark
    test_output
    test_table_rows
    test_plausibility
    test_fmu_units
    test_montecarlo
    test_montecarlo_merge
    test_montecarlo_memory
    test_results_folder
    test_stiffness
    test_random
    test_sensor_noise
    test_together
    test_actuation
    test_single_rod
    test_tune
    test_registration
    test_literature_controllers
    test_arc
    test_contracts
    test_plugins
    test_docs)
foreach(t IN LISTS HYSERVO_TESTS)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE hyservo_test_support GTest::gtest_main hyservo_warnings)
  target_compile_definitions(
    ${t} PRIVATE HYSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                 HYSERVO_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The closed loop and the lanes compiled once more for a processor with FMA (x86-64-v3), in a
# library of their own as a plugin would be (hidden symbols, so that its inline functions are
# not merged with the baseline ones), called by test_together: their results must be the baseline
# library's bit for bit (no contraction: -ffp-contract=off, CMakeLists.txt). Only where the
# building processor runs such code.
include(CheckCXXSourceRuns)
set(CMAKE_REQUIRED_FLAGS -march=x86-64-v3)
check_cxx_source_runs(
  "int main() { return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") ? 0 : 1; }"
  HYSERVO_RUNS_X86_64_V3)
unset(CMAKE_REQUIRED_FLAGS)
if(HYSERVO_RUNS_X86_64_V3)
  add_library(fp_contract_here SHARED fp_contract_here.cpp)
  target_link_libraries(fp_contract_here PRIVATE hyservo::hyservo hyservo_warnings)
  target_compile_options(fp_contract_here PRIVATE -march=x86-64-v3)
  set_target_properties(fp_contract_here PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                    VISIBILITY_INLINES_HIDDEN ON)
  target_link_libraries(test_together PRIVATE fp_contract_here)
  target_compile_definitions(test_together PRIVATE HYSERVO_TEST_FMA_BUILD=1)
endif()

# Every public header compiles alone (no header relies on another included before it).
if(NOT HYSERVO_SANITIZED)
  add_test(NAME headers_self_contained
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/headers_self_contained.sh" "${CMAKE_CXX_COMPILER}"
                   "${CMAKE_C_COMPILER}" "${PROJECT_SOURCE_DIR}"
                   "${PROJECT_BINARY_DIR}/generated/include")
endif()

# The layers of tests/layers.toml: no include breaks a never-rule beyond the known ones, no
# header loop.
if(NOT HYSERVO_SANITIZED)
  add_test(NAME layers COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py"
                               "${PROJECT_SOURCE_DIR}")
  # No source file over 400 lines.
  add_test(NAME file_sizes COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/check_file_sizes.py"
                                   "${PROJECT_SOURCE_DIR}")
endif()

# The command-line tool end to end: exit codes, files written, messages (cli_end_to_end: help,
# run, check, batch and bad input; cli_end_to_end_studies: the studies, plugins and readers).
add_test(NAME cli_end_to_end
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh" "$<TARGET_FILE:hyservo_cli>"
                 "${PROJECT_SOURCE_DIR}")
add_test(NAME cli_end_to_end_studies
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli_studies_test.sh"
                 "$<TARGET_FILE:hyservo_cli>" "${PROJECT_SOURCE_DIR}")
set_tests_properties(cli_end_to_end cli_end_to_end_studies PROPERTIES TIMEOUT 600)

# Figures and the HTML report (needs Debian's python3 with python3-matplotlib; test.sh installs it).
add_test(NAME plot_and_report
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/test_report.py"
                 "$<TARGET_FILE:hyservo_cli>" "${PROJECT_SOURCE_DIR}")
set_tests_properties(plot_and_report PROPERTIES TIMEOUT 600)

# MATLAB .mat output read back with scipy.io.loadmat (Debian python3-scipy; test.sh installs it).
add_test(NAME mat_output
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/test_mat.py"
                 "$<TARGET_FILE:hyservo_cli>" "${PROJECT_SOURCE_DIR}")
set_tests_properties(mat_output PROPERTIES TIMEOUT 600)

# find_package(hyservo) works after cmake --install: install into a scratch prefix and build a
# small consumer against it. The Debian package (CPack) works unpacked into a clean root.
if(NOT HYSERVO_SANITIZED)
  add_test(NAME deb_package COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/package/deb_test.sh"
                                    "${PROJECT_BINARY_DIR}" "${PROJECT_SOURCE_DIR}")
  set_tests_properties(deb_package PROPERTIES TIMEOUT 600)
  # pip install --no-build-isolation . in a fresh venv (a whole build of its own the first time).
  add_test(NAME pip_package COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/package/pip_test.sh"
                                    "${CMAKE_CURRENT_BINARY_DIR}/pip_test" "${PROJECT_SOURCE_DIR}")
  set_tests_properties(pip_package PROPERTIES TIMEOUT 1500)
  add_test(NAME package_consumer
           COMMAND "${CMAKE_COMMAND}" -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package
                   -DEXAMPLE_DIR=${PROJECT_SOURCE_DIR}/examples/custom-controller
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_test
                   "-DPYTHON=$<$<BOOL:${HYSERVO_HAVE_PYTHON}>:${Python3_EXECUTABLE}>"
                   -DPYTHON_INSTALL_DIR=${HYSERVO_PYTHON_INSTALL_DIR} -P
                   "${CMAKE_CURRENT_SOURCE_DIR}/package/run_package_test.cmake")
  set_tests_properties(package_consumer PROPERTIES TIMEOUT 600)
endif()

# The plugin example built in this tree (CI also builds it against an install: package_consumer),
# and a plugin that claims another hyservo version, which must be refused before it runs.
add_library(example_pd_plugin MODULE "${PROJECT_SOURCE_DIR}/examples/custom-controller/example_pd.cpp")
target_link_libraries(example_pd_plugin PRIVATE hyservo::hyservo)
add_library(mismatched_plugin MODULE plugins/mismatched_plugin.cpp)
target_link_libraries(mismatched_plugin PRIVATE hyservo::hyservo)
add_library(failing_plugin MODULE plugins/failing_plugin.cpp)
target_link_libraries(failing_plugin PRIVATE hyservo::hyservo)
target_compile_definitions(test_contracts PRIVATE HYSERVO_EXAMPLE_PLUGIN="$<TARGET_FILE:example_pd_plugin>")
add_dependencies(test_contracts example_pd_plugin)
target_compile_definitions(
  test_plugins PRIVATE HYSERVO_MISMATCHED_PLUGIN="$<TARGET_FILE:mismatched_plugin>"
                       HYSERVO_FAILING_PLUGIN="$<TARGET_FILE:failing_plugin>")
add_dependencies(test_plugins mismatched_plugin failing_plugin)
set_property(TEST cli_end_to_end cli_end_to_end_studies PROPERTY ENVIRONMENT
             "HYSERVO_EXAMPLE_PLUGIN=$<TARGET_FILE:example_pd_plugin>;HYSERVO_MISMATCHED_PLUGIN=$<TARGET_FILE:mismatched_plugin>")

# The C interface from C: the CLI writes the reference run, the C program replays it.
enable_language(C)
add_executable(c_api_test c_api_test.c)
set_target_properties(c_api_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(c_api_test PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(c_api_test PRIVATE hyservo::hyservo m)
add_test(NAME c_api
         COMMAND sh -c "\"$1\" run --controller srise --set simulation.horizon_s=1 --quiet --out \"$3\" --force && \"$2\" \"$3/srise.csv\""
                 sh "$<TARGET_FILE:hyservo_cli>" "$<TARGET_FILE:c_api_test>" "${CMAKE_CURRENT_BINARY_DIR}/c_api_run")

# The FMUs of `hyservo export-fmu`, run and validated by fmusim (../shared/tools/fmusim, built by
# the test; skipped with a message where it is not there). Not under the sanitizers: an
# instrumented FMU binary cannot be loaded into the uninstrumented fmusim.
if(NOT HYSERVO_SANITIZED)
  add_test(NAME fmu_export
           COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/test_fmu.py"
                   "$<TARGET_FILE:hyservo_cli>" "${PROJECT_SOURCE_DIR}"
                   "${CMAKE_CURRENT_BINARY_DIR}/fmu_test")
  set_tests_properties(fmu_export PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
  # The same FMUs through the FMU Compliance Checker (../shared/tools/fmucheck, built by the test).
  add_test(NAME fmu_compliance
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/fmu_compliance.sh"
                   "$<TARGET_FILE:hyservo_cli>" "${PROJECT_SOURCE_DIR}"
                   "${CMAKE_CURRENT_BINARY_DIR}/fmu_compliance")
  set_tests_properties(fmu_compliance PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()

# The README's GNU parallel recipe, run for real (Debian's parallel; skipped where absent).
add_test(NAME parallel_recipe COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/parallel_recipe.sh"
                                      "$<TARGET_FILE:hyservo_cli>" "${PROJECT_SOURCE_DIR}")
set_tests_properties(parallel_recipe PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)

# Nothing written is lost to --force, a second writer or a signal (SIGINT, SIGTERM, SIGKILL).
add_test(NAME results_folder_cli
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/results_folder_cli.sh"
                 "$<TARGET_FILE:hyservo_cli>" "${PROJECT_SOURCE_DIR}")
set_tests_properties(results_folder_cli PROPERTIES TIMEOUT 300)

# The README's Slurm job array and dependent merge on a single-node Slurm started for the test
# (scripts/slurm-local.sh; skipped, exit 77, without root or Debian's slurm-wlm and munge).
if(NOT HYSERVO_SANITIZED)
  add_test(NAME slurm_recipe COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/slurm-local.sh" --test
                                     "$<TARGET_FILE:hyservo_cli>")
  set_tests_properties(slurm_recipe PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
