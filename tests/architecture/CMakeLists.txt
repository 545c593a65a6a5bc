# The folder rules of docs/ARCHITECTURE.md, checked on the source tree, with a positive control:
# the same check on a fixture tree with one planted violation of each kind must find them all.
add_test(NAME architecture.folders_depend_one_way_and_heavy_libraries_stay_inside
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)
add_test(NAME architecture.positive_control_finds_every_planted_violation
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/fixture
                 -DEXPECT=upward,unknown,opencv,eigen,foreign-source
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)
# One test per folder, so a failure names the room that broke the rules.
foreach(folder schemas runtime formats host firmware_sim toolchain/synth toolchain/bootstrap toolchain/review
               toolchain/nn toolchain/train toolchain/export toolchain/onnx toolchain/cli bench)
  string(REPLACE "/" "." name "${folder}")
  add_test(NAME architecture.${name}.uses_only_what_its_layer_may
           COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DFOLDER=${folder}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)
  set_tests_properties(architecture.${name}.uses_only_what_its_layer_may PROPERTIES LABELS architecture)
endforeach()
set_tests_properties(architecture.folders_depend_one_way_and_heavy_libraries_stay_inside
                     architecture.positive_control_finds_every_planted_violation PROPERTIES LABELS architecture)
