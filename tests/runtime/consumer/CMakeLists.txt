# A project outside the tree that uses an installed trajcast (cmake --install, or the Debian
# package: scripts/package-test): find_package + trajcast::runtime, in C11 as an ECU project.
cmake_minimum_required(VERSION 3.20)
project(trajcast_consumer LANGUAGES C CXX)
find_package(trajcast 0.2 REQUIRED)  # SameMinorVersion: a 0.3 install is not taken for 0.2
add_executable(consumer main.c)
set_target_properties(consumer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(consumer PRIVATE trajcast::runtime)
set_target_properties(consumer PROPERTIES LINKER_LANGUAGE CXX)
