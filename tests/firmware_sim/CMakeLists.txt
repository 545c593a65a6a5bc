# The firmware simulator's tests (built whenever firmware_sim is).
if(TARGET trajcast_firmware_sim)
  trajcast_add_test_suite(firmware_sim_tests
    SOURCES rules_test.cc faults_test.cc memory_work_test.cc cli_test.cc batch_test.cc box_test.cc ensemble_test.cc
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

# The exported default model replayed on a run's test windows gives the trainer's ADE/FDE
# (scripts/test-windows; trainer_ade_match.sh).
if(TARGET trajcast AND TARGET firmware_sim)
  find_program(TRAJCAST_PYTHON3 python3 REQUIRED)
  add_test(NAME firmware_sim.replays_the_trainers_test_windows_with_its_ade
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/trainer_ade_match.sh $<TARGET_FILE:trajcast> $<TARGET_FILE:firmware_sim>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/trainer_ade_work)
  set_tests_properties(firmware_sim.replays_the_trainers_test_windows_with_its_ade PROPERTIES
                       LABELS "firmware_sim;train" TIMEOUT 600)
endif()

# firmware_sim under valgrind memcheck on a short replay (valgrind_replay.sh; label valgrind,
# skipped when valgrind is missing). Not in sanitizer builds: ASan and valgrind do not mix.
# valgrind_positive_control must fail under the same memcheck options (the check can fire).
if(TARGET firmware_sim AND TARGET firmware_sim_make_test_model AND NOT TRAJCAST_SANITIZED)
  add_executable(valgrind_positive_control valgrind_positive_control.cc)
  trajcast_set_warnings(valgrind_positive_control)
  add_test(NAME firmware_sim.valgrind_memcheck_short_replay
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/valgrind_replay.sh $<TARGET_FILE:firmware_sim>
                   $<TARGET_FILE:firmware_sim_make_test_model> $<TARGET_FILE:valgrind_positive_control>
                   ${CMAKE_CURRENT_BINARY_DIR}/valgrind_work)
  set_tests_properties(firmware_sim.valgrind_memcheck_short_replay PROPERTIES
                       LABELS "firmware_sim;valgrind" SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
