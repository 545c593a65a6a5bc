# The firmware simulator: plays the ECU, so it links the runtime (plus the host-side formats for the
# tracks CSV, atomic writes and the model reader) and never OpenCV or Eigen.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The latency histogram PNG comes from trajcast_plot (std + libpng), added beside formats/.
add_library(trajcast_firmware_sim STATIC
  alloc_counter.cc feed.cc simulator.cc report.cc cli.cc)
target_include_directories(trajcast_firmware_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_firmware_sim
  PUBLIC trajcast_runtime trajcast_formats nlohmann_json::nlohmann_json CLI11::CLI11)
if(TARGET trajcast_plot)
  target_link_libraries(trajcast_firmware_sim PRIVATE trajcast_plot)
  target_compile_definitions(trajcast_firmware_sim PRIVATE TRAJCAST_FIRMWARE_SIM_HAVE_PLOT=1)
else()
  target_compile_definitions(trajcast_firmware_sim PRIVATE TRAJCAST_FIRMWARE_SIM_HAVE_PLOT=0)
endif()
trajcast_set_warnings(trajcast_firmware_sim)

add_executable(firmware_sim main.cc)
target_link_libraries(firmware_sim PRIVATE trajcast_firmware_sim)
trajcast_set_warnings(firmware_sim)
install(TARGETS firmware_sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# `trajcast simulate` (the toolchain is configured before this directory, and only with OpenCV).
if(TARGET trajcast)
  target_sources(trajcast PRIVATE ${PROJECT_SOURCE_DIR}/toolchain/cli/simulate.cc)
  target_link_libraries(trajcast PRIVATE trajcast_firmware_sim)
endif()
