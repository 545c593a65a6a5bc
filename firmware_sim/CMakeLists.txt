# The firmware simulator plays the ECU: it links the runtime, the host-side formats (tracks CSV,
# KITTI labels, model reader, atomic writes) and the host library (latency histogram PNG, the
# allocation counter), never OpenCV, Eigen or toolchain code (DESIGN.md; checked by
# tests/architecture). `trajcast simulate` links trajcast_firmware_sim from the toolchain side.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(trajcast_firmware_sim STATIC feed.cc simulator.cc report.cc cli.cc)
target_include_directories(trajcast_firmware_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_firmware_sim
  PUBLIC trajcast_runtime trajcast_formats nlohmann_json::nlohmann_json CLI11::CLI11
  PRIVATE trajcast_host trajcast_alloc_counter)
trajcast_set_warnings(trajcast_firmware_sim)

add_executable(firmware_sim main.cc)
target_link_libraries(firmware_sim PRIVATE trajcast_firmware_sim)
trajcast_set_warnings(firmware_sim)
install(TARGETS firmware_sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
