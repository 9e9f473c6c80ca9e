# cmake -DBUILD_DIR=… -DSOURCE_DIR=… -DWORK_DIR=… -P run_package_test.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${WORK_DIR}/prefix"
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed")
endif()
foreach(f share/doc/hyservo/LICENSE share/doc/hyservo/CITATION.cff share/hyservo/tools/hyservo_compare.py
          share/hyservo/tools/hyservo_identify.py share/bash-completion/completions/hyservo
          share/zsh/vendor-completions/_hyservo share/man/man1/hyservo.1
          share/hyservo/scenarios/consistent-case1.toml)
  if(NOT EXISTS "${WORK_DIR}/prefix/${f}")
    message(FATAL_ERROR "the install lacks ${f}")
  endif()
endforeach()
# The installed tool exports an FMU (it finds the FMU binary in <libdir>/hyservo/).
execute_process(COMMAND "${WORK_DIR}/prefix/bin/hyservo" export-fmu --controller srise --out
                        "${WORK_DIR}/fmu" RESULT_VARIABLE rc)
if(rc OR NOT EXISTS "${WORK_DIR}/fmu/hyservo_srise.fmu")
  message(FATAL_ERROR "the installed hyservo export-fmu failed")
endif()

# The Python module, when built: importable from the install alone (its RPATH finds the
# installed library), and it runs.
if(PYTHON)
  set(ENV{PYTHONPATH} "${WORK_DIR}/prefix/${PYTHON_INSTALL_DIR}")
  execute_process(
    COMMAND "${PYTHON}" -c
            "import hyservo, sys; r = hyservo.simulate(hyservo.default_scenario({'simulation.horizon_s': 1.0}), 'srise'); assert hyservo.__file__.startswith(sys.argv[1]), hyservo.__file__; assert r.completed and r.metrics['max_abs_error_m'] < 1e-3; print('installed Python module', hyservo.__version__, 'from', hyservo.__file__)"
            "${WORK_DIR}/prefix"
    RESULT_VARIABLE rc)
  if(rc)
    message(FATAL_ERROR "the installed Python module does not import and run")
  endif()
  unset(ENV{PYTHONPATH})
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${WORK_DIR}/build"
                        "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix" -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the consumer failed")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${WORK_DIR}/build" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer failed")
endif()
execute_process(COMMAND "${WORK_DIR}/build/consumer" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "the consumer failed")
endif()

# The plugin example, built against the install like a user's own controller, run by the
# installed tool through run, batch and montecarlo.
set(example "${EXAMPLE_DIR}")
execute_process(COMMAND "${CMAKE_COMMAND}" -S "${example}" -B "${WORK_DIR}/example"
                        "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix" -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the plugin example failed")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${WORK_DIR}/example" RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the plugin example failed")
endif()
set(hyservo "${WORK_DIR}/prefix/bin/hyservo")
set(plugin "${WORK_DIR}/example/libexample_pd.so")
foreach(
  command IN
  ITEMS "run;${example}/example.toml;--controller;example_pd,srise;--out;${WORK_DIR}/run;--quiet"
        "batch;${example}/example.toml;--grid;controllers.example_pd.kp=120,160;--grid;simulation.horizon_s=2.0;--out;${WORK_DIR}/batch.csv"
        "montecarlo;${example}/example.toml;--samples;3;--controller;example_pd;--out;${WORK_DIR}/mc")
  execute_process(COMMAND "${hyservo}" ${command} --plugin "${plugin}" RESULT_VARIABLE rc
                  OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc)
    message(FATAL_ERROR "installed hyservo ${command} --plugin failed (${rc}): ${out}${err}")
  endif()
endforeach()
file(READ "${WORK_DIR}/run/summary.json" summary)
string(FIND "${summary}" "\"example_pd\"" at)
if(at LESS 0)
  message(FATAL_ERROR "the plugin's controller is not in summary.json")
endif()
message(STATUS "plugin example: run, batch, montecarlo from the install: ok")
