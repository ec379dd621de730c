/// Fuzz target: one line of `neuroservo distance` input (tools/neuroservo/distance_input.hpp),
/// then the certified shortest distance of the two cylinders, as the sub-command runs them. A bad
/// line must give BadInput (or the geometry library's std::invalid_argument), nothing else.
#include "distance_input.hpp"
#include "fuzz_support.hpp"
#include "neuroservo/geometry/distance.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);
  if (line.find('\n') != std::string::npos) return -1;  // the CLI splits lines first
  std::optional<nlohmann::json> id;
  try {
    const auto [a, b] = neuroservo::cli::distance::parse_line(line, id);
    neuroservo::geometry::DistanceOptions options;
    options.on_failure = neuroservo::geometry::OnFailure::flag;  // the CLI's setting
    const auto r = neuroservo::geometry::shortest_distance(a, b, options);
    if (!(r.r() >= 0.0)) {
      std::fprintf(stderr, "fuzz finding: distance %g is not >= 0\n", r.r());
      std::abort();
    }
  } catch (const neuroservo::cli::distance::BadInput&) {
  } catch (const std::invalid_argument&) {
  } catch (const std::exception& e) {
    neuroservo::fuzz::finding(e);
  }
  return 0;
}
