#include "neuroservo/regions/backends.hpp"

#include "neuroservo/regions/cerebellum_snn.hpp"
#include "neuroservo/regions/planning_snn.hpp"
#include "neuroservo/regions/high_visual_cortex_snn.hpp"
#include "neuroservo/regions/prediction_snn.hpp"
#include "neuroservo/regions/summary_snn.hpp"
#include "neuroservo/regions/visual_cortex_snn.hpp"

#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/high_visual_cortex.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/visual_cortex.hpp>

namespace neuroservo::regions {

std::unique_ptr<PrimaryVisualCortex> make_primary_visual_cortex(const VisualCortexServiceConfig& c) {
  if (c.backend.backend == Backend::snn) {
    try {
      return std::make_unique<VisualCortexSnn>(c.model.path, c.calibration);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
  }
  return std::make_unique<VisualCortexTeacher>(c.calibration, c.params);
}

std::unique_ptr<HighVisualCortex> make_high_visual_cortex(const HighVisualCortexServiceConfig& c) {
  if (c.backend.backend == Backend::snn) {
    try {  // refuses a model of another module, layout or calibration
      return std::make_unique<HighVisualCortexSnn>(c.model.path, c.calibration);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
  }
  return std::make_unique<HighVisualCortexTeacher>(c.calibration, c.params);
}

std::unique_ptr<Predictor> make_predictor(const PredictionMemberConfig& c) {
  if (c.backend.backend == Backend::snn) {
    std::string path = c.model.path;
    const std::string tag = "{member}";
    for (auto at = path.find(tag); at != std::string::npos; at = path.find(tag, at))
      path.replace(at, tag.size(), std::to_string(c.params.member));
    try {
      return std::make_unique<PredictionMemberSnn>(path, c.params.member, c.params.horizon);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
  }
  return std::make_unique<PredictionMemberTeacher>(c.params);
}

std::unique_ptr<PredictionSummariser> make_prediction_summariser(const PredictionSummaryConfig& c) {
  if (c.backend.backend == Backend::snn) {
    try {
      return std::make_unique<PredictionSummarySnn>(c.model.path, c.params.horizon,
                                                    c.params.expected_members);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
  }
  return std::make_unique<PredictionSummaryTeacher>(c.params.horizon);
}

std::unique_ptr<Planning> make_planning(const PlanningServiceConfig& c,
                                        const task::TaskParams& task) {
  if (c.backend.backend == Backend::snn) {
    std::unique_ptr<PlanningSnn> snn;
    try {
      snn = std::make_unique<PlanningSnn>(c.calibration, c.params, c.model.path);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
    snn->set_task(task);  // refuses a task the models were not trained for
    return snn;
  }
  PlanningTeacher::Params p = c.params;
  p.s_T = task.s_T;
  p.tau_max = task.tau_max;
  return std::make_unique<PlanningTeacher>(c.calibration, p);
}

std::unique_ptr<Cerebellum> make_cerebellum(const CerebellumConfig& c,
                                            const task::TaskParams& task) {
  if (c.backend.backend == Backend::snn) {
    std::unique_ptr<CerebellumSnn> snn;
    try {
      snn = std::make_unique<CerebellumSnn>(c.model.path);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
    snn->set_task(task);  // refuses a task the model's gate was not trained for
    return snn;
  }
  CerebellumTeacher::Params p;
  p.repulsion = c.gains.repulsion_params(task);
  return std::make_unique<CerebellumTeacher>(p);
}

}  // namespace neuroservo::regions
