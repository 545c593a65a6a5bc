# Training throughput, trajcast::nn::Cnn vs PyTorch (torch_train.py, optional) in the same run.
add_executable(train_bench train_bench.cc)
target_link_libraries(train_bench PRIVATE trajcast_nn)
target_compile_definitions(train_bench PRIVATE
  TRAJCAST_TORCH_TRAIN_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/torch_train.py")
trajcast_set_warnings(train_bench)
trajcast_host_target(train_bench)
