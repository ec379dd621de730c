#include "neuroservo/task/task.hpp"

namespace neuroservo::task {

const io::Table<TaskParams>& TaskParams::table() {
  using T = TaskParams;
  static const io::Table<T> t{
      "task",
      {{&T::s_T, {"s_T", io::positive(), "µm", "too-close threshold: the pair is too close when r <= s_T"}},
       {&T::tau_max, {"tau_max", io::positive(), "", "bound of the drive norm (eq. 19)"}}}};
  return t;
}

void TaskParams::validate(const std::string& where) const { table().check(*this, where); }

}  // namespace neuroservo::task
