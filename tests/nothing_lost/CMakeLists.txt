# Nothing lost: `trajcast train` killed with SIGKILL at several points, then --resume'd, gives the
# uninterrupted run's model file byte for byte; the same seed and data give the same file.
if(TARGET trajcast)
  find_program(TRAJCAST_BASH bash REQUIRED)
  add_test(NAME nothing_lost.train_killed_and_resumed
           COMMAND ${TRAJCAST_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/train_kill_resume.sh $<TARGET_FILE:trajcast>
                   ${CMAKE_CURRENT_BINARY_DIR}/kill_resume_work 4)
  # Alone: the kill points are spread over a measured run time, which other tests would distort.
  set_tests_properties(nothing_lost.train_killed_and_resumed PROPERTIES LABELS "nothing_lost" TIMEOUT 600 RUN_SERIAL ON)
endif()
