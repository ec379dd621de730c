#include "neuroservo/regions/interfaces.hpp"

namespace neuroservo::regions {

VisualState PrimaryVisualCortex::step(std::uint64_t k, const cv::Mat& frame1,
                                      const cv::Mat& frame2) {
  if (last_step_ && k == *last_step_) return last_;  // re-published step: the same answer
  if (last_step_ && k < *last_step_) reset();         // a new episode
  computing_ = k;
  last_ = compute(frame1, frame2);
  last_step_ = k;
  return last_;
}

}  // namespace neuroservo::regions
