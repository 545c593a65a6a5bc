# trajcast_review: applying a person's keep/drop decisions and the agreement statistics of the
# automatic failure test against human labels (standard library + JSON; no OpenCV).
find_package(nlohmann_json 3 REQUIRED)

add_library(trajcast_review STATIC review.cc)
add_library(trajcast::review ALIAS trajcast_review)
target_include_directories(trajcast_review PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_review PUBLIC trajcast_formats PRIVATE nlohmann_json::nlohmann_json)
trajcast_set_warnings(trajcast_review)

if(TARGET trajcast)
  target_sources(trajcast PRIVATE ${PROJECT_SOURCE_DIR}/toolchain/cli/review.cc)
  target_link_libraries(trajcast PRIVATE trajcast_review)
endif()
