# The bad-input corpus (cases.tsv through run_corpus.sh): the real `trajcast` CLI and
# `firmware_sim` on missing, empty, truncated, foreign and malformed inputs, bad flags and
# unwritable outputs; exit status, a one-line message, no partial output, previous outputs kept.
if(TARGET trajcast AND TARGET firmware_sim AND TARGET firmware_sim_make_test_model)
  find_program(TRAJCAST_BASH bash REQUIRED)
  add_test(NAME bad_input.corpus
           COMMAND ${TRAJCAST_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/run_corpus.sh $<TARGET_FILE:trajcast>
                   $<TARGET_FILE:firmware_sim> $<TARGET_FILE:firmware_sim_make_test_model>
                   ${CMAKE_CURRENT_BINARY_DIR}/corpus_work ${CMAKE_CURRENT_SOURCE_DIR}/cases.tsv)
  set_tests_properties(bad_input.corpus PROPERTIES LABELS "bad_input" TIMEOUT 300)
endif()
