#include "neuroservo/regions/backends.hpp"

#include "neuroservo/regions/cerebellum_snn.hpp"
#include "neuroservo/regions/planning_snn.hpp"
#include "neuroservo/regions/high_visual_cortex_snn.hpp"
#include "neuroservo/regions/prediction_snn.hpp"
#include "neuroservo/regions/shadow.hpp"
#include "neuroservo/regions/summary_snn.hpp"
#include "neuroservo/regions/visual_cortex_snn.hpp"

#include <functional>

#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/high_visual_cortex.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/visual_cortex.hpp>

namespace neuroservo::regions {

namespace {

/// The snn backend, beside its teacher when the config asks `shadow: teacher` (shadow.hpp).
template <class R>
std::unique_ptr<R> with_shadow(const BackendChoice& b, std::unique_ptr<R> snn,
                               const std::function<std::unique_ptr<R>()>& teacher) {
  if (!b.shadow_teacher) return snn;
  return shadowed(std::move(snn), teacher());
}

}  // namespace

std::unique_ptr<PrimaryVisualCortex> make_primary_visual_cortex(const VisualCortexServiceConfig& c) {
  auto teacher = [&]() -> std::unique_ptr<PrimaryVisualCortex> {
    return std::make_unique<VisualCortexTeacher>(c.calibration, c.params);
  };
  if (c.backend.backend == Backend::snn) {
    std::unique_ptr<PrimaryVisualCortex> snn;
    try {
      // The tracking keys the file shares with the teacher (hidden_motion, gate_px, ...), with
      // the snn backend's own view_agreement_px.
      VisualCortexSnn::Params p = c.snn_params;
      const double agreement = p.tracking.view_agreement_px;
      p.tracking = c.params.tracking();
      p.tracking.view_agreement_px = agreement;
      snn = std::make_unique<VisualCortexSnn>(c.model.path, c.calibration, c.stages, p);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
    return with_shadow<PrimaryVisualCortex>(c.backend, std::move(snn), teacher);
  }
  return teacher();
}

std::unique_ptr<HighVisualCortex> make_high_visual_cortex(const HighVisualCortexServiceConfig& c) {
  auto teacher = [&]() -> std::unique_ptr<HighVisualCortex> {
    return std::make_unique<HighVisualCortexTeacher>(c.calibration, c.params);
  };
  if (c.backend.backend == Backend::snn) {
    std::unique_ptr<HighVisualCortex> snn;
    try {  // refuses a model of another module, layout or calibration
      snn = std::make_unique<HighVisualCortexSnn>(c.model.path, c.calibration);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
    return with_shadow<HighVisualCortex>(c.backend, std::move(snn), teacher);
  }
  return teacher();
}

std::unique_ptr<Predictor> make_predictor(const PredictionMemberConfig& c) {
  auto teacher = [&]() -> std::unique_ptr<Predictor> {
    return std::make_unique<PredictionMemberTeacher>(c.params);
  };
  if (c.backend.backend == Backend::snn) {
    std::unique_ptr<Predictor> snn;
    std::string path = c.model.path;
    const std::string tag = "{member}";
    for (auto at = path.find(tag); at != std::string::npos; at = path.find(tag, at))
      path.replace(at, tag.size(), std::to_string(c.params.member));
    try {
      snn = std::make_unique<PredictionMemberSnn>(path, c.params.member, c.params.horizon);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
    return with_shadow<Predictor>(c.backend, std::move(snn), teacher);
  }
  return teacher();
}

std::unique_ptr<PredictionSummariser> make_prediction_summariser(const PredictionSummaryConfig& c) {
  auto teacher = [&]() -> std::unique_ptr<PredictionSummariser> {
    return std::make_unique<PredictionSummaryTeacher>(c.params.horizon);
  };
  if (c.backend.backend == Backend::snn) {
    std::unique_ptr<PredictionSummariser> snn;
    try {
      snn = std::make_unique<PredictionSummarySnn>(c.model.path, c.params.horizon,
                                                   c.params.expected_members);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
    return with_shadow<PredictionSummariser>(c.backend, std::move(snn), teacher);
  }
  return teacher();
}

std::unique_ptr<Planning> make_planning(const PlanningServiceConfig& c,
                                        const task::TaskParams& task) {
  auto teacher = [&]() -> std::unique_ptr<Planning> {
    PlanningTeacher::Params p = c.params;
    p.s_T = task.s_T;
    p.tau_max = task.tau_max;
    return std::make_unique<PlanningTeacher>(c.calibration, p);
  };
  if (c.backend.backend == Backend::snn) {
    std::unique_ptr<PlanningSnn> snn;
    try {
      snn = std::make_unique<PlanningSnn>(c.calibration, c.params, c.model.path);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
    snn->set_task(task);  // refuses a task the models were not trained for
    return with_shadow<Planning>(c.backend, std::move(snn), teacher);
  }
  return teacher();
}

std::unique_ptr<Cerebellum> make_cerebellum(const CerebellumConfig& c,
                                            const task::TaskParams& task) {
  auto teacher = [&]() -> std::unique_ptr<Cerebellum> {
    CerebellumTeacher::Params p;
    p.repulsion = c.gains.repulsion_params(task);
    return std::make_unique<CerebellumTeacher>(p);
  };
  if (c.backend.backend == Backend::snn) {
    std::unique_ptr<CerebellumSnn> snn;
    try {
      snn = std::make_unique<CerebellumSnn>(c.model.path);
    } catch (const std::exception& e) {
      throw io::ConfigError(c.model.where + ": " + e.what());
    }
    snn->set_task(task);  // refuses a task the model's gate was not trained for
    return with_shadow<Cerebellum>(c.backend, std::move(snn), teacher);
  }
  return teacher();
}

}  // namespace neuroservo::regions
