/// `neuroservo distance`: shortest distance of cylinder pairs, JSON lines in, JSON lines out
/// (SPEC §3 eq. 11, certified; see neuroservo/geometry/distance.hpp).
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "command.hpp"
#include "distance_input.hpp"
#include "neuroservo/geometry/distance.hpp"

namespace {

using nlohmann::json;

json array(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

}  // namespace

static neuroservo::cli::Registration reg{
    "distance", "Shortest distance of cylinder pairs (JSON lines in, JSON lines out)",
    [](CLI::App& app) -> neuroservo::cli::Run {
      struct Args {
        std::string input;
        neuroservo::geometry::DistanceOptions options;
      };
      auto args = std::make_shared<Args>();
      args->options.on_failure = neuroservo::geometry::OnFailure::flag;
      app.add_option("--input", args->input, "Read JSON lines from FILE instead of stdin")
          ->option_text("FILE")
          ->check(CLI::ExistingFile);
      app.add_option("--gap-tolerance", args->options.gap_tolerance,
                     "Certificate tolerance in µm: r minus the support-function lower bound")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--overlap-tolerance", args->options.overlap_tolerance,
                     "Closest points nearer than this (µm) count as contact: overlap, r = 0")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
      app.footer(
          "Input: one JSON object per line, units µm, e.g.\n"
          "  {\"a\":{\"p\":[0,0,0],\"d\":[1,0,0],\"R\":492.5},"
          "\"b\":{\"p\":[0,2000,0],\"d\":[0,1,0],\"R\":492.5,\"L\":5000}}\n"
          "p: end-face centre; d: axis from the end face into the body (normalised; zero is an\n"
          "error); R: radius > 0; L: length > 0, omitted = semi-infinite. An optional \"id\" is\n"
          "echoed back.\n"
          "Output: one JSON object per input line, in order: r, s = pb - pa, theta, phi (s in\n"
          "spherical form), pa, pb (closest points), overlap, gap (certified bound on the error of\n"
          "r), certified, path. An empty or malformed line gives {\"error\": \"line N: ...\"}\n"
          "naming what is wrong, and the rest of the stream is still processed.\n"
          "Exit status: 0 if every line was answered and certified, 1 otherwise.");
      return [args]() -> int {
        std::ifstream file;
        if (!args->input.empty()) {
          file.open(args->input);
          if (!file) throw std::runtime_error("--input: cannot open " + args->input);
        }
        std::istream& in = args->input.empty() ? std::cin : file;
        bool all_ok = true;
        std::string line;
        for (long n = 1; std::getline(in, line); ++n) {
          nlohmann::ordered_json out;  // keys in the documented order
          std::optional<json> id;  // echoed back, also with an error
          try {
            const auto [a, b] = neuroservo::cli::distance::parse_line(line, id);
            if (id) out["id"] = *id;
            const auto r = neuroservo::geometry::shortest_distance(a, b, args->options);
            out["r"] = r.r();
            out["s"] = array(r.s);
            out["theta"] = r.sph.theta;
            out["phi"] = r.sph.phi;
            out["pa"] = array(r.pa);
            out["pb"] = array(r.pb);
            out["overlap"] = r.overlap;
            out["gap"] = r.gap;
            out["certified"] = r.certified;
            out["path"] = neuroservo::geometry::to_string(r.path);
            if (!r.certified) all_ok = false;
          } catch (const std::exception& e) {  // BadInput, or the library's own validation
            nlohmann::ordered_json err;
            if (id) err["id"] = *id;
            err["error"] = "line " + std::to_string(n) + ": " + e.what();
            out = std::move(err);
            all_ok = false;
          }
          std::cout << out.dump() << std::endl;
        }
        return all_ok ? 0 : 1;
      };
    }};
