# The offline toolchain: one folder per stage (video -> tracks -> model), each a library, and
# cli/, which builds the one `trajcast` executable from them (one file per subcommand).
# OpenCV stays inside synth/ and bootstrap/ (their public headers are OpenCV-free), Eigen inside
# nn/, train/ and export/ (docs/ARCHITECTURE.md; checked by tests/architecture).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio video dnn tracking)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

foreach(stage synth bootstrap review nn train report)  # export/ is added from the top (its fold library)
  add_subdirectory(${stage})
endforeach()
add_subdirectory(cli)
