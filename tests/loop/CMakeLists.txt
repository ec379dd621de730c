# The loop declaration (common/loop) and the paper's typed vectors (common/task).
neuroservo_test(test_loop SOURCES test_loop.cpp DEPS neuroservo::loop neuroservo::task)
