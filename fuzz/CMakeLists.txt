# Fuzz targets (libFuzzer) and their regression replays.
#
# TRAJCAST_BUILD_FUZZ=ON (scripts/fuzz configures clang-14 with this and the sanitizer flags):
#   fuzz_<target> libFuzzer executables and fuzz_make_seeds, the seed-corpus generator.
# With the test suite on (any compiler): fuzz_replay_<target>, the same LLVMFuzzerTestOneInput
#   under a plain main, and one CTest per fuzz/regressions/<target>/ folder that replays every
#   input checked in there (each crash the fuzzers found stays fixed).
#
# Targets (fuzz/<target>_fuzz.cc): model_loader, model_struct (the loader's TestOneInput with the
# structure-aware mutator of model_struct_mutator.cc, model_struct_ops.cc and model_struct_pack.cc),
# sequence, tracks_csv, kitti_labels, decisions_csv, model_file_reader, and onnx_import (the ONNX
# importer, toolchain/onnx; where it is built: with the toolchain or in the fuzz build).
set(fuzz_targets model_loader sequence tracks_csv kitti_labels decisions_csv model_file_reader)
if(TARGET trajcast_onnx)
  list(APPEND fuzz_targets onnx_import)
endif()

function(trajcast_fuzz_common target)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE trajcast_formats trajcast_fold trajcast_runtime trajcast_runtime_planning)
  if(TARGET trajcast_onnx)
    target_link_libraries(${target} PRIVATE trajcast_onnx)
    target_compile_definitions(${target} PRIVATE TRAJCAST_FUZZ_HAVE_ONNX=1)
  endif()
  trajcast_set_warnings(${target})
endfunction()

if(TRAJCAST_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TRAJCAST_BUILD_FUZZ needs clang (libFuzzer); use scripts/fuzz")
  endif()
  # The object API for the mutator, from a copy of the schema in its own namespace, so the
  # classes the runtime and formats compile from the normal header are not defined twice.
  file(READ ${PROJECT_SOURCE_DIR}/schemas/trajcast_model.fbs schema_text)
  string(REPLACE "namespace trajcast.schema;" "namespace trajcast.fuzzschema;" schema_text "${schema_text}")
  set(fuzz_gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
  file(WRITE ${fuzz_gen}/trajcast_model_fuzz.fbs "${schema_text}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schemas/trajcast_model.fbs)
  add_custom_command(
    OUTPUT ${fuzz_gen}/trajcast_model_fuzz_generated.h
    COMMAND ${FLATC_EXECUTABLE} --cpp --gen-object-api --scoped-enums -o ${fuzz_gen} ${fuzz_gen}/trajcast_model_fuzz.fbs
    DEPENDS ${fuzz_gen}/trajcast_model_fuzz.fbs
    COMMENT "flatc: the object API for the structure-aware mutator")
  add_custom_target(trajcast_fuzz_schema_gen DEPENDS ${fuzz_gen}/trajcast_model_fuzz_generated.h)

  foreach(t IN LISTS fuzz_targets)
    add_executable(fuzz_${t} ${t}_fuzz.cc)
    trajcast_fuzz_common(fuzz_${t})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
  add_executable(fuzz_model_struct model_loader_fuzz.cc model_struct_mutator.cc model_struct_ops.cc
                 model_struct_pack.cc)
  trajcast_fuzz_common(fuzz_model_struct)
  target_include_directories(fuzz_model_struct PRIVATE ${fuzz_gen})
  add_dependencies(fuzz_model_struct trajcast_fuzz_schema_gen)
  target_link_options(fuzz_model_struct PRIVATE -fsanitize=fuzzer)

  add_executable(fuzz_make_seeds make_seeds.cc)
  trajcast_fuzz_common(fuzz_make_seeds)
endif()

if(TRAJCAST_BUILD_TESTS)
  foreach(t IN LISTS fuzz_targets)
    add_executable(fuzz_replay_${t} ${t}_fuzz.cc replay_main.cc)
    trajcast_fuzz_common(fuzz_replay_${t})
  endforeach()
  # model_struct inputs are model files: the loader's replay runs them.
  file(GLOB regression_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/regressions/*)
  foreach(dir IN LISTS regression_dirs)
    get_filename_component(t ${dir} NAME)
    set(exe ${t})
    if(t STREQUAL "model_struct")
      set(exe model_loader)
    endif()
    if(IS_DIRECTORY ${dir} AND TARGET fuzz_replay_${exe})
      add_test(NAME fuzz.regressions.${t} COMMAND fuzz_replay_${exe} ${dir})
      set_tests_properties(fuzz.regressions.${t} PROPERTIES LABELS fuzz)
    endif()
  endforeach()
endif()
