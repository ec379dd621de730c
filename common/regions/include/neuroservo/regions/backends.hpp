#pragma once
/// @file backends.hpp
/// The one place brain regions are constructed: from a region's config (service_config.hpp, the
/// same struct for its service and for every in-process loop), the backend the config chose.
/// `teacher` is the classical pipeline (SPEC §3). `snn` is the region's trained spiking network;
/// until a region has one, choosing it throws io::ConfigError naming the file and the key, e.g.
/// "deploy/config/teacher/vh.yaml: key 'backend': snn: vh has no spiking-network backend yet
/// (use backend: teacher)".
#include <memory>

#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/regions/service_config.hpp>

namespace neuroservo::regions {

std::unique_ptr<PrimaryVisualCortex> make_primary_visual_cortex(const VisualCortexServiceConfig& c);
std::unique_ptr<HighVisualCortex> make_high_visual_cortex(const HighVisualCortexServiceConfig& c);
/// Member `c.params.member` of the ensemble.
std::unique_ptr<Predictor> make_predictor(const PredictionMemberConfig& c);
std::unique_ptr<PredictionSummariser> make_prediction_summariser(const PredictionSummaryConfig& c);
/// The planner; its s_T and τ_max are the task's (Planning::set_task), until then `task`'s.
std::unique_ptr<Planning> make_planning(const PlanningServiceConfig& c,
                                        const task::TaskParams& task = {});
/// The cerebellum; its s_T is the task's (Cerebellum::set_task), until then `task`'s.
std::unique_ptr<Cerebellum> make_cerebellum(const CerebellumConfig& c,
                                            const task::TaskParams& task = {});

}  // namespace neuroservo::regions
