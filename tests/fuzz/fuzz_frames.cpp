/// Fuzz target: feature extraction (the V1 teacher, vision::FeatureExtractor) on arbitrary 8-bit
/// frames. Bytes 0 and 1 give the size (16 to 143 pixels a side), the rest the pixels (row-major,
/// zero-padded). The frame is extracted twice, the second time tracking the first result, as a
/// camera's consecutive frames are. Any exception is a finding: every such frame is valid input.
#include <neuroservo/vision/features.hpp>

#include <opencv2/core.hpp>

#include <cmath>
#include <cstring>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return -1;
  const int w = 16 + data[0] % 128, h = 16 + data[1] % 128;
  cv::Mat frame(h, w, CV_8UC1, cv::Scalar(0));
  std::memcpy(frame.data, data + 2, std::min<std::size_t>(size - 2, std::size_t(w) * h));
  static const neuroservo::vision::FeatureExtractor extractor;
  try {
    const auto first = extractor.extract(frame);
    const auto second = extractor.extract(frame, &first);
    for (const auto* f : {&first, &second})
      for (const auto& o : f->object)
        if (o.reliable && !(o.uv.allFinite() && std::isfinite(o.radius_px))) {
          std::fprintf(stderr, "fuzz finding: a reliable object with non-finite features\n");
          std::abort();
        }
  } catch (const std::exception& e) {
    neuroservo::fuzz::finding(e);
  }
  return 0;
}
