# cmake -DEXE=path -DNAME=trajcast -DVERSION=${PROJECT_VERSION} -DFORECASTER_H=.../forecaster.h -P
# `NAME --version` exits 0 and prints exactly "NAME VERSION (model schema MAJOR.MINOR)": the version
# of project() in the top CMakeLists.txt, and the schema the runtime reads (kSchemaMajor and
# kSchemaMinor, read here from the header's text, not from the program).
file(STRINGS ${FORECASTER_H} major REGEX "kSchemaMajor = [0-9]+;")
file(STRINGS ${FORECASTER_H} minor REGEX "kSchemaMinor = [0-9]+;")
if(NOT major MATCHES "kSchemaMajor = ([0-9]+)")
  message(FATAL_ERROR "no kSchemaMajor in ${FORECASTER_H}")
endif()
set(major ${CMAKE_MATCH_1})
if(NOT minor MATCHES "kSchemaMinor = ([0-9]+)")
  message(FATAL_ERROR "no kSchemaMinor in ${FORECASTER_H}")
endif()
set(minor ${CMAKE_MATCH_1})
set(expect "${NAME} ${VERSION} (model schema ${major}.${minor})")
execute_process(COMMAND ${EXE} --version OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
string(STRIP "${out}" out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${EXE} --version exited ${rc}: ${err}")
endif()
if(NOT out STREQUAL expect)
  message(FATAL_ERROR "${EXE} --version printed '${out}', expected '${expect}'")
endif()
message(STATUS "${out}")
