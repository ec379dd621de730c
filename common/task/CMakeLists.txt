# neuroservo::task — the paper's vectors as types (x_t, τ; vectors.hpp) and the task's parameters
# (s_T, τ_max; task.hpp), the bottom of every layer.
neuroservo_library(task SOURCES src/task.cpp DEPS Eigen3::Eigen neuroservo::io)
