# Generates trajcast_model_generated.h from the schema at build time with flatc.
find_program(FLATC_EXECUTABLE flatc REQUIRED)
set(TRAJCAST_SCHEMA ${CMAKE_CURRENT_SOURCE_DIR}/trajcast_model.fbs)
set(TRAJCAST_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated CACHE INTERNAL "")
set(generated ${TRAJCAST_GENERATED_DIR}/trajcast_model_generated.h)
add_custom_command(
  OUTPUT ${generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TRAJCAST_GENERATED_DIR}
  COMMAND ${FLATC_EXECUTABLE} --cpp --scoped-enums -o ${TRAJCAST_GENERATED_DIR} ${TRAJCAST_SCHEMA}
  DEPENDS ${TRAJCAST_SCHEMA}
  COMMENT "flatc: generating the model schema header")
add_custom_target(trajcast_schema_gen DEPENDS ${generated})

# Build-tree-only interface: the generated header and FlatBuffers' headers. Never exported:
# the runtime's public headers do not include generated code.
add_library(trajcast_schema INTERFACE)
add_dependencies(trajcast_schema trajcast_schema_gen)
target_include_directories(trajcast_schema INTERFACE $<BUILD_INTERFACE:${TRAJCAST_GENERATED_DIR}>)
