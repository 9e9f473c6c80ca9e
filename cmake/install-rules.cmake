include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(DIRECTORY include/hyservo DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(FILES "${PROJECT_BINARY_DIR}/generated/include/hyservo/core/version.hpp"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/hyservo/core")
install(
  TARGETS hyservo_core hyservo
  EXPORT hyservoTargets
  ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(TARGETS hyservo_cli RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(FILES "${HYSERVO_CLI_SHARE}/bash-completion/completions/hyservo"
        DESTINATION "${CMAKE_INSTALL_DATADIR}/bash-completion/completions")
install(FILES "${HYSERVO_CLI_SHARE}/zsh/vendor-completions/_hyservo"
        DESTINATION "${CMAKE_INSTALL_DATADIR}/zsh/vendor-completions")
install(FILES "${HYSERVO_CLI_SHARE}/man/man1/hyservo.1" DESTINATION "${CMAKE_INSTALL_MANDIR}/man1")
install(DIRECTORY scenarios/ DESTINATION "${CMAKE_INSTALL_DATADIR}/hyservo/scenarios")
install(DIRECTORY benchmarks/ DESTINATION "${CMAKE_INSTALL_DATADIR}/hyservo/benchmarks")
install(PROGRAMS tools/hyservo_report.py tools/hyservo_compare.py tools/hyservo_figures.py tools/hyservo_bode.py
                 tools/hyservo_identify.py tools/hyservo_scorecard.py tools/hyservo_study_sections.py
                 tools/hyservo_results.py DESTINATION "${CMAKE_INSTALL_DATADIR}/hyservo/tools")
install(FILES LICENSE CITATION.cff README.md DESTINATION "${CMAKE_INSTALL_DOCDIR}")

set(HYSERVO_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/hyservo")
install(
  EXPORT hyservoTargets
  NAMESPACE hyservo::
  DESTINATION "${HYSERVO_CMAKE_DIR}")
configure_package_config_file(cmake/hyservoConfig.cmake.in
                              "${PROJECT_BINARY_DIR}/hyservoConfig.cmake"
                              INSTALL_DESTINATION "${HYSERVO_CMAKE_DIR}")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/hyservoConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/hyservoConfig.cmake"
              "${PROJECT_BINARY_DIR}/hyservoConfigVersion.cmake"
        DESTINATION "${HYSERVO_CMAKE_DIR}")
