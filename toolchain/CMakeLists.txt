# The offline toolchain: one CLI, `trajcast`, one file per subcommand in cli/.
# OpenCV is used by bootstrap/ only, Eigen by train/ only (DESIGN.md).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio video dnn tracking)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_executable(trajcast main.cc)
target_include_directories(trajcast PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json trajcast_formats trajcast_runtime)
trajcast_set_warnings(trajcast)
trajcast_host_target(trajcast)
install(TARGETS trajcast RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Each part adds its libraries and its cli/*.cc files to `trajcast` (target_sources).
foreach(part nn train synth review bootstrap report)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
