# A Debian package of the install (`cpack -G DEB` in a build folder, tests/package/deb_test.sh):
# the library, its headers and CMake package, the CLI, the FMU binary, the scenarios and tools,
# and the Python module, under /usr. The shared libraries it needs are found by dpkg-shlibdeps;
# the Python module needs numpy, and find_package(hyservo) the development packages of the
# libraries its headers and CMake package name.
set(CPACK_PACKAGE_NAME "hyservo")
set(CPACK_PACKAGE_VENDOR "hyservo developers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Simulation and control of valve-controlled electro-hydraulic servo systems (SRISE, RISE)")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_GENERATOR "DEB")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "hyservo developers <hyservo@invalid>")
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS "${PROJECT_BINARY_DIR}")
set(CPACK_DEBIAN_PACKAGE_DEPENDS
    "python3-numpy, nlohmann-json3-dev, libeigen3-dev, libnlopt-dev")
include(CPack)
