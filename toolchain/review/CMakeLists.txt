# Review: applying a person's keep/drop decisions (formats/decisions_csv.h) and the agreement of
# the automatic failure test with human labels (standard library + JSON; no OpenCV).
add_library(trajcast_review STATIC apply_decisions.cc agreement.cc)
add_library(trajcast::review ALIAS trajcast_review)
target_include_directories(trajcast_review PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_review PUBLIC trajcast_formats PRIVATE nlohmann_json::nlohmann_json)
trajcast_set_warnings(trajcast_review)
