# Debian packages of the two install components (`cpack -G DEB` in a configured and built tree;
# scripts/release makes them in the `package` preset's build, scripts/package-test installs and
# uses them):
#   runtime_dev -> trajcast-runtime-dev  libtrajcast_runtime.a, its headers, the model schema and
#                                        the CMake package: what an ECU project links
#   tools       -> trajcast-tools        trajcast and firmware_sim with their man pages
# Each package carries LICENSE, THIRD_PARTY_NOTICES.md, CHANGELOG.md and a Debian copyright file
# in /usr/share/doc/<package>/.

# Man pages from the programs' own --help (cmake/help_to_man.cmake), so they cannot drift from it.
# A cross build cannot run the programs, and a sanitized one would report its own findings at
# exit; neither makes packages.
set(man_programs "")
if(NOT CMAKE_CROSSCOMPILING AND NOT TRAJCAST_SANITIZED)
  foreach(program trajcast firmware_sim)
    if(TARGET ${program})
      list(APPEND man_programs ${program})
    endif()
  endforeach()
endif()
set(trajcast_man_summary "vehicle trajectory forecasting from a dashcam: the offline toolchain")
set(firmware_sim_man_summary "replay tracks through the trajcast runtime under a per-frame deadline")
set(man_pages "")
foreach(program IN LISTS man_programs)
  set(page ${PROJECT_BINARY_DIR}/man/${program}.1.gz)
  add_custom_command(OUTPUT ${page}
    COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${program}> -DNAME=${program}
            -DVERSION=${PROJECT_VERSION} "-DSUMMARY=${${program}_man_summary}" -DOUT=${page}
            -P ${PROJECT_SOURCE_DIR}/cmake/help_to_man.cmake
    DEPENDS ${program} ${PROJECT_SOURCE_DIR}/cmake/help_to_man.cmake
    COMMENT "man page of ${program} from its --help")
  list(APPEND man_pages ${page})
  install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT tools)
endforeach()
if(man_pages)
  add_custom_target(trajcast_man_pages ALL DEPENDS ${man_pages})
endif()

set(packaged_components runtime_dev)
if(TARGET trajcast OR TARGET firmware_sim)
  list(APPEND packaged_components tools)
endif()
set(package_of_runtime_dev trajcast-runtime-dev)
set(package_of_tools trajcast-tools)
foreach(component IN LISTS packaged_components)
  install(FILES LICENSE THIRD_PARTY_NOTICES.md CHANGELOG.md cmake/packaging/copyright
          DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/${package_of_${component}} COMPONENT ${component})
endforeach()

set(CPACK_PACKAGE_NAME trajcast)
set(CPACK_PACKAGE_VENDOR "trajcast")
set(CPACK_PACKAGE_CONTACT "trajcast maintainers <maintainers@users.noreply.trajcast.example>")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
# Each component's description below begins with its own synopsis line. CPack's DEB generator puts
# the package-wide summary in front of it unless that summary is CPack's default, so it stays that.
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${CMAKE_PROJECT_NAME} built using CMake")
set(CPACK_GENERATOR DEB)
set(CPACK_COMPONENTS_ALL ${packaged_components})
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)  # executables only: CMake never strips a static library
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # NAME_VERSION_ARCH.deb
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)

set(CPACK_DEBIAN_RUNTIME_DEV_PACKAGE_NAME trajcast-runtime-dev)
set(CPACK_DEBIAN_RUNTIME_DEV_PACKAGE_SECTION libdevel)
# Nothing at run time: the library is static and its CMake package finds no other package. The
# imported target links with the C++ driver (it carries cxx_std_17), hence the recommendations.
set(CPACK_DEBIAN_RUNTIME_DEV_PACKAGE_RECOMMENDS "cmake (>= 3.20), g++")
set(CPACK_COMPONENT_RUNTIME_DEV_DESCRIPTION
    "trajcast ECU runtime: static library, headers, model schema, CMake package
The allocation-free, exception-free trajcast forecaster for an ECU project:
libtrajcast_runtime.a, the trajcast/*.h headers (C99 and C++17), the model
file's FlatBuffers schema, and the CMake package: find_package(trajcast)
then link trajcast::runtime.")

set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME trajcast-tools)
set(CPACK_DEBIAN_TOOLS_PACKAGE_SECTION science)
set(CPACK_DEBIAN_TOOLS_PACKAGE_SHLIBDEPS ON)  # dpkg-shlibdeps: OpenCV, libpng, libstdc++ ...
set(CPACK_COMPONENT_TOOLS_DESCRIPTION
    "trajcast toolchain: vehicle trajectory forecasting from dashcam video
trajcast bootstraps vehicle tracks from dashcam video, trains and evaluates
trajectory forecasters (a 1-D CNN and baselines), exports model files for the
trajcast runtime and writes reports; firmware_sim replays tracks through the
runtime frame by frame under a deadline, as an ECU would.")

include(CPack)
