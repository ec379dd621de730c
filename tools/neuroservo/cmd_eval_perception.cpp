/// @file cmd_eval_perception.cpp
/// `neuroservo eval perception --module v1|vh --model MODEL --data TEST.h5 --out DIR` (vh also
/// `--traces DIR`: the states an eval run visited): a
/// perception region's spiking network on a test set against the truth, beside the classical
/// teacher on the same samples. The dispatcher; each module's evaluation is its own file
/// (eval_perception_v1.cpp, eval_perception_vh.cpp).
#include "eval_perception.hpp"
#include "command.hpp"

#include <iostream>

#include <neuroservo/io/config.hpp>
#include <neuroservo/io/home.hpp>
#include <neuroservo/regions/service_config.hpp>

#include <stdexcept>

namespace neuroservo::cli {

void add_eval_perception(CLI::App& eval, std::shared_ptr<EvalPerceptionOptions> o,
                         CLI::App** sub) {
  CLI::App* c = eval.add_subcommand(
      "perception",
      "A perception region's spiking network on a test set (neuroservo dataset with a seed never "
      "used for training), beside its classical teacher on the same samples. v1 (Fig. 7 / Table "
      "II, Fig. 10): error of every feature (u, v per object and camera in px of the frames and "
      "of the full resolution, alpha in rad, radii) with its Gaussian fit, separated vs "
      "overlapping views, validity precision and recall, firing rate and synaptic operations per "
      "layer, batch-1 inference time; writes DIR/perception_v1.json, v1_errors.csv and "
      "fig7_v1.png, fig10_v1.png. vh: the error of r, theta, phi against the certified truth with "
      "Gaussian fits (mean, std; Fig. 7, Table II), firing rate and synaptic operations per layer "
      "(Fig. 10), batch-1 inference time on this thread; writes DIR/perception_vh.json, "
      "vh_errors.csv, fig7_vh.png, fig10_vh.png (" +
          io::resolve_data("plot/fig7.py") + ")");
  // The v1 stage options take the ranges VisualCortexSnn::Params declares (its config keys').
  const auto& v1_params = regions::VisualCortexSnn::Params::table();
  c->add_option("--module", o->module, "Region")->required()->check(CLI::IsMember({"v1", "vh"}));
  auto* model = c->add_option("--model", o->model, "Model file (neuroservo train MODULE); or --config")
                    ->check(CLI::ExistingFile);
  c->add_option("--config", o->config,
                "The region's service config with backend: snn (e.g. deploy/config/snn/v1.yaml): "
                "its model files and stage keys, instead of --model and, for v1, --fovea, --axis "
                "and their options")
      ->check(CLI::ExistingFile)
      ->excludes(model);
  auto* data = c->add_option(
                    "--data", o->data,
                    "Test set (neuroservo dataset --module MODULE with a seed never used for "
                    "training); or, for vh, --traces")
                    ->check(CLI::ExistingFile);
  c->add_option("--traces", o->traces,
                "vh: instead of --data, the states an eval avoidance run visited "
                "(DIR/traces/episode_*.csv): VH on the loop's own distribution, its r error by "
                "the truth's r; the calibration is the model's own (traces record none)")
      ->check(CLI::ExistingDirectory)
      ->excludes(data);
  c->add_option("--max-r", o->max_r_um, "vh with --traces: only states with true r up to this [um]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  c->add_option("--trace-x", o->trace_x,
                "vh with --traces: VH's input, the rig's true features or V1's published ones "
                "(what the loop fed it)")
      ->capture_default_str()
      ->check(CLI::IsMember({"true", "v1"}));
  c->add_option("--out", o->out, "Output directory")->required();
  c->add_option("--count", o->count, "Samples of --data (or --traces) used (0: all)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000000));
  c->add_flag("!--no-teacher", o->teacher, "v1: do not run the classical teacher beside it");
  c->add_flag("!--no-plot", o->plot, "Do not draw the figures");
  c->add_option("--fovea", o->fovea,
                "v1: the foveal stages' models (neuroservo train v1_fovea), coarse to fine "
                "(--fovea WIDE FINE, as the backend's fovea_wide_model and fovea_model), run "
                "after --model's global stage")
      ->check(CLI::ExistingFile);
  c->add_option("--fovea-passes", o->v1.fovea_passes,
                "v1 with --fovea: passes per view, each recentred on the last answer")
      ->capture_default_str()
      ->check(in_range(v1_params.spec<int>("fovea_passes")));
  c->add_flag("!--global-alpha", o->v1.fovea_alpha,
              "v1 with --fovea: publish the global stage's alpha, not the fovea's");
  c->add_option("--axis", o->axis,
                "v1 with --fovea: the axis stage's model (neuroservo train v1_axis), run after "
                "the fine stage, as the backend's axis_model")
      ->check(CLI::ExistingFile);
  c->add_option("--axis-gate", o->v1.axis_gate_rad,
                "v1 with --axis: its alpha is used only this close to the foveal one [rad]")
      ->capture_default_str()
      ->check(in_range(v1_params.spec<double>("axis_gate_rad")));
  c->add_option("--axis-near", o->v1.axis_near_radii,
                "v1 with --axis: the near point's distance behind the end face [the view's radii]")
      ->capture_default_str()
      ->check(in_range(v1_params.spec<double>("axis_near_radii")));
  c->add_option("--axis-far", o->v1.axis_far_radii,
                "v1 with --axis: the far point's distance behind the end face [the view's radii]")
      ->capture_default_str()
      ->check(in_range(v1_params.spec<double>("axis_far_radii")));
  c->add_option("--axis-passes", o->v1.axis_passes,
                "v1 with --axis: runs per point, each recentred on the last answer")
      ->capture_default_str()
      ->check(in_range(v1_params.spec<int>("axis_passes")));
  c->add_option("--axis-min-body", o->v1.axis_min_body_radii,
                "v1 with --axis: the shortest body along alpha the check accepts [radii]")
      ->capture_default_str()
      ->check(in_range(v1_params.spec<double>("axis_min_body_radii")));
  c->add_flag("!--no-axis-check", o->v1.axis_check,
              "v1 with --axis: do not publish a view invalid when its axis point is off every body");
  *sub = c;
}

namespace {

/// --config's models and stage keys in place of the options they stand for.
EvalPerceptionOptions from_config(EvalPerceptionOptions o) {
  io::ConfigReader cfg = io::ConfigReader::from_file(o.config);
  if (o.module == "v1") {
    const regions::VisualCortexServiceConfig v = regions::load_visual_cortex_config(cfg);
    if (v.backend.backend != regions::Backend::snn)
      throw std::invalid_argument("--config " + o.config + ": backend is not snn");
    o.model = v.model.path;
    o.fovea = v.stages.fovea;
    o.axis = v.stages.axis;
    o.v1 = v.snn_params;
  } else {
    const regions::HighVisualCortexServiceConfig v = regions::load_high_visual_cortex_config(cfg);
    if (v.backend.backend != regions::Backend::snn)
      throw std::invalid_argument("--config " + o.config + ": backend is not snn");
    o.model = v.model.path;
  }
  return o;
}

}  // namespace

int run_eval_perception(const EvalPerceptionOptions& opt) {
  try {
    if (opt.model.empty() && opt.config.empty()) {
      std::cerr << "neuroservo eval perception: --model or --config is required\n";
      return 2;
    }
    const EvalPerceptionOptions o = opt.config.empty() ? opt : from_config(opt);
    if (o.module == "v1" && o.data.empty()) {
      std::cerr << "neuroservo eval perception: v1 needs --data (--traces is vh's)\n";
      return 2;
    }
    if (o.module == "vh" && o.data.empty() == o.traces.empty()) {
      std::cerr << "neuroservo eval perception: vh needs --data TEST.h5 or --traces DIR\n";
      return 2;
    }
    if (o.module == "v1") return run_eval_perception_v1(o);
    if (o.module == "vh") return run_eval_perception_vh(o);
    std::cerr << "eval perception: no module '" << o.module << "'\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "neuroservo eval perception: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace neuroservo::cli
