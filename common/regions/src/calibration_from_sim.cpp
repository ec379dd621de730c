/// neuroservo-calibration-from-sim: writes a calibration file from the simulator's exact model at
/// the rig's initial poses (ᶜᵘJ_w is pose-independent in the orthographic model; ᶜᵅJ_w is taken
/// at each object's initial pose). A stand-in until `neuroservo calibrate` regresses them from
/// known axis steps; the file says so in its header.
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/sim/rig.hpp>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include <iostream>
#include <sstream>

using namespace neuroservo;

int main(int argc, char** argv) {
  CLI::App app("Writes deploy/config/calibration.yaml from the simulator's exact image Jacobians "
               "(not a calibration run).");
  std::string rig_file, out_file;
  app.add_option("--rig", rig_file,
                 "rig service config (YAML; its `rig` section is used, as neuroservo-rig reads it)")
      ->check(CLI::ExistingFile);
  app.add_option("--out", out_file, "calibration file to write")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    sim::RigConfig cfg;
    if (!rig_file.empty()) {
      const YAML::Node root = YAML::LoadFile(rig_file);
      if (root["rig"]) cfg = sim::from_yaml(root["rig"]);
    }
    const sim::Rig rig(cfg);
    const sim::Truth t = rig.truth();
    regions::Calibration c;
    c.J_u = t.J_u;
    c.J_alpha = t.J_alpha;
    for (int o = 0; o < 2; ++o) {
      c.radius_um[o] = rig.object(o).radius_um;
      c.length_um[o] = rig.object(o).length_um;
      c.v0_px[o] = rig.camera(o).principal_point().y();
    }
    c.source = "simulator model (exact), not a calibration run";
    std::ostringstream h;
    h << "source: simulator model (exact), not a calibration run\n"
      << "Written by neuroservo-calibration-from-sim --rig "
      << (rig_file.empty() ? std::string("<defaults>") : rig_file) << " --out " << out_file << "\n"
      << "J_u in px of the published frames (camera downscale " << cfg.cameras[0].downscale << ", "
      << cfg.cameras[1].downscale << "); J_alpha at each object's initial pose.\n"
      << "Replace with the output of `neuroservo calibrate` once that exists.";
    regions::save_calibration(out_file, c, h.str());
    std::cout << "wrote " << out_file << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "neuroservo-calibration-from-sim: " << e.what() << "\n";
    return 1;
  }
}
