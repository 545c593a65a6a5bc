# The firmware simulator's tests (built whenever firmware_sim is).
if(TARGET trajcast_firmware_sim)
  trajcast_add_test_suite(firmware_sim_tests
    SOURCES rules_test.cc faults_test.cc memory_work_test.cc cli_test.cc batch_test.cc
    LIBS trajcast_firmware_sim trajcast_formats trajcast_fold trajcast_runtime trajcast_alloc_counter
    LABELS firmware_sim)
  target_compile_definitions(firmware_sim_tests PRIVATE FIRMWARE_SIM_EXE="$<TARGET_FILE:firmware_sim>")
  add_dependencies(firmware_sim_tests firmware_sim)
endif()

# A random-weight model writer for manual replays (not a test; not installed).
if(TARGET trajcast_formats)
  add_executable(firmware_sim_make_test_model make_test_model.cc)
  target_include_directories(firmware_sim_make_test_model PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(firmware_sim_make_test_model PRIVATE trajcast_formats trajcast_fold trajcast_runtime)
  trajcast_set_warnings(firmware_sim_make_test_model)
endif()

# `trajcast simulate` (only where the toolchain is built).
if(TARGET trajcast AND TARGET trajcast_firmware_sim)
  add_test(NAME firmware_sim.trajcast_simulate_runs_the_same_simulator
           COMMAND ${CMAKE_COMMAND} -DTRAJCAST=$<TARGET_FILE:trajcast>
                   -DMAKE_MODEL=$<TARGET_FILE:firmware_sim_make_test_model>
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/trajcast_simulate_work
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/trajcast_simulate.cmake)
  set_tests_properties(firmware_sim.trajcast_simulate_runs_the_same_simulator PROPERTIES LABELS firmware_sim)
endif()
