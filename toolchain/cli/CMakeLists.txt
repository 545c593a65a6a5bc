# `trajcast`: one file per subcommand, each binding flags to one stage's library call.
# `simulate` exists only where the firmware simulator is built.
add_executable(trajcast main.cc import.cc import_onnx.cc train.cc eval.cc export.cc inspect.cc synth.cc bootstrap.cc
               review.cc merge.cc report.cc)
target_include_directories(trajcast PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json trajcast_formats trajcast_runtime
                      trajcast_synth trajcast_bootstrap trajcast_review trajcast_train trajcast_export trajcast_onnx trajcast_report)
if(TARGET trajcast_firmware_sim)
  target_sources(trajcast PRIVATE simulate.cc)
  target_link_libraries(trajcast PRIVATE trajcast_firmware_sim)
  target_compile_definitions(trajcast PRIVATE TRAJCAST_HAVE_SIMULATE=1)
endif()
trajcast_set_warnings(trajcast)
trajcast_host_target(trajcast)
install(TARGETS trajcast RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
