# trajcast_report: the self-contained HTML/Markdown report and the review page (standard library,
# nlohmann-json, the PNG chart writer, and train's Eigen-free method table; no OpenCV, no Eigen).
find_package(nlohmann_json 3 REQUIRED)

add_library(trajcast_report STATIC report.cc report_inputs.cc report_sections.cc report_figures.cc report_render.cc
            review_page.cc util.cc)
add_library(trajcast::report ALIAS trajcast_report)
target_include_directories(trajcast_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(trajcast_report PUBLIC trajcast_formats trajcast_host PRIVATE trajcast_train nlohmann_json::nlohmann_json)
trajcast_set_warnings(trajcast_report)
trajcast_host_target(trajcast_report)

