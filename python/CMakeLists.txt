# The Python module: pybind11, the C++ half `hyservo._hyservo` beside the package's Python half,
# built into <build dir>/python/hyservo/ (PYTHONPATH=<build dir>/python) and installed into the
# interpreter's platlib path under the install prefix.
pybind11_add_module(_hyservo MODULE NO_EXTRAS src/module.cpp src/py_controller.cpp
                    src/py_vector_controller.cpp src/py_identify.cpp src/py_tools.cpp)
target_link_libraries(_hyservo PRIVATE hyservo::hyservo hyservo_warnings)
set(HYSERVO_PYTHON_BUILD_DIR "${PROJECT_BINARY_DIR}/python/hyservo")
set_target_properties(_hyservo PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${HYSERVO_PYTHON_BUILD_DIR}")
# The package's Python half beside the module, copied again whenever it changes.
set(HYSERVO_PYTHON_FILES __init__.py analysis.py identification.py results.py studies.py cluster.py
                         tools.py _cli.py _data.py)
set(HYSERVO_PYTHON_BUILT)
foreach(file IN LISTS HYSERVO_PYTHON_FILES)
  add_custom_command(
    OUTPUT "${HYSERVO_PYTHON_BUILD_DIR}/${file}"
    COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${CMAKE_CURRENT_SOURCE_DIR}/hyservo/${file}"
            "${HYSERVO_PYTHON_BUILD_DIR}/${file}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/hyservo/${file}"
    COMMENT "hyservo Python package: ${file}")
  list(APPEND HYSERVO_PYTHON_BUILT "${HYSERVO_PYTHON_BUILD_DIR}/${file}")
endforeach()
add_custom_target(hyservo_python_package ALL DEPENDS ${HYSERVO_PYTHON_BUILT})
# The shipped scenarios and tools where the package looks for them (hyservo/_data.py): in the build
# tree, links to the source tree's.
file(MAKE_DIRECTORY "${HYSERVO_PYTHON_BUILD_DIR}/share/hyservo")
foreach(dir scenarios tools)
  file(CREATE_LINK "${PROJECT_SOURCE_DIR}/${dir}" "${HYSERVO_PYTHON_BUILD_DIR}/share/hyservo/${dir}"
       SYMBOLIC)
endforeach()
add_dependencies(_hyservo hyservo_python_package)

# The interpreter's platlib under the prefix: its default scheme's path when that lies under the
# prefix (Debian: /usr/local/lib/python3.11/dist-packages for /usr/local), else the posix_prefix
# scheme's (lib/python3.11/site-packages).
execute_process(
  COMMAND
    "${Python3_EXECUTABLE}" -c
    "import sys, sysconfig; p = sys.argv[1].rstrip('/'); d = sysconfig.get_path('platlib'); print(d[len(p) + 1:] if d.startswith(p + '/') else sysconfig.get_path('platlib', 'posix_prefix', vars={'base': p, 'platbase': p})[len(p) + 1:])"
    "${CMAKE_INSTALL_PREFIX}"
  OUTPUT_VARIABLE HYSERVO_PYTHON_DEFAULT_INSTALL_DIR
  OUTPUT_STRIP_TRAILING_WHITESPACE)
set(HYSERVO_PYTHON_INSTALL_DIR "${HYSERVO_PYTHON_DEFAULT_INSTALL_DIR}"
    CACHE STRING "Where the hyservo Python package is installed, relative to the prefix")
# The package's own folder, relative to the prefix: "." for the wheel (setup.py), where the prefix
# is the package folder and bin/, lib/ and share/ lie inside it.
set(HYSERVO_PYTHON_PACKAGE_DIR "${HYSERVO_PYTHON_INSTALL_DIR}/hyservo"
    CACHE STRING "Where the hyservo package's files go, relative to the prefix")
file(RELATIVE_PATH _hyservo_rpath "/prefix/${HYSERVO_PYTHON_PACKAGE_DIR}"
     "/prefix/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(_hyservo PROPERTIES INSTALL_RPATH "$ORIGIN/${_hyservo_rpath}")
install(TARGETS _hyservo LIBRARY DESTINATION "${HYSERVO_PYTHON_PACKAGE_DIR}")
list(TRANSFORM HYSERVO_PYTHON_FILES PREPEND hyservo/ OUTPUT_VARIABLE _hyservo_python_sources)
install(FILES ${_hyservo_python_sources} DESTINATION "${HYSERVO_PYTHON_PACKAGE_DIR}")

if(HYSERVO_BUILD_TESTS)
  # The module against the CLI (python3-pytest).
  add_test(NAME python_module
           COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider
                   "${CMAKE_CURRENT_SOURCE_DIR}/tests")
  set_tests_properties(
    python_module
    PROPERTIES TIMEOUT 600
               ENVIRONMENT
               "PYTHONPATH=${PROJECT_BINARY_DIR}/python;HYSERVO_BIN=$<TARGET_FILE:hyservo_cli>;HYSERVO_SOURCE_DIR=${PROJECT_SOURCE_DIR};HYSERVO_EXAMPLE_PLUGIN=$<TARGET_FILE:example_pd_plugin>")
endif()

if(HYSERVO_BUILD_TESTS)
  # The example notebook, executed (python3-nbconvert, python3-ipykernel).
  add_test(NAME python_notebook
           COMMAND "${Python3_EXECUTABLE}" -m nbconvert --to notebook --execute
                   "${PROJECT_SOURCE_DIR}/examples/python/quickstart.ipynb" --output-dir
                   "${PROJECT_BINARY_DIR}/python/executed")
  set_tests_properties(
    python_notebook PROPERTIES TIMEOUT 600 ENVIRONMENT
                               "PYTHONPATH=${PROJECT_BINARY_DIR}/python;HYSERVO_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
