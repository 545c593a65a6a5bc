# The CNN on Eigen: gradient checks, reference forward, Adam, checkpoints, export round trip,
# and the PyTorch cross-check (skips with a message when /usr/bin/python3 has no torch).
trajcast_add_test_suite(nn_tests
  SOURCES cnn_test.cc cnn_state_test.cc cnn_torch_test.cc cnn_runtime_test.cc
  LIBS trajcast_nn trajcast_formats trajcast_runtime
  LABELS nn)
