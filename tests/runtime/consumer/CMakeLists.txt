# A project outside the tree that uses an installed trajcast: find_package + trajcast::runtime.
cmake_minimum_required(VERSION 3.20)
project(trajcast_consumer LANGUAGES C CXX)
find_package(trajcast 0.1 REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE trajcast::runtime)
set_target_properties(consumer PROPERTIES LINKER_LANGUAGE CXX)
