/// @file cmd_train_ppo.cpp
/// `neuroservo train cerebellum --ppo`: PPO fine-tuning of a trained cerebellum model
/// (evaluation/cerebellum_ppo.hpp: episodes, rewards, actor and critic), its progress, its model
/// file, and the held-out table before and after. Options of `train` (train_ppo.hpp).
#include "train_ppo.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include <neuroservo/control/gains.hpp>
#include <neuroservo/control/tuning.hpp>
#include <neuroservo/evaluation/config.hpp>
#include <neuroservo/regions/cerebellum_snn.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace neuroservo::cli::train_ppo {

namespace {

using nlohmann::json;
using evaluation::CerebellumPpoOptions;

struct Setup {
  snn::Model model;
  evaluation::PpoWorld world;
  control::ControlGains gains;
  std::string gamma_c_source;
};

snn::Model load_from(const std::string& path) {
  try {
    return snn::load_model(path, "cerebellum");
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("--from: ") + e.what() +
                             " (--ppo fine-tunes a model of neuroservo train cerebellum)");
  }
}

Setup prepare(Options& o) {
  Setup s{load_from(o.from), {}, {}, {}};
  const std::string where = "--from '" + o.from + "'";
  regions::CerebellumCoding::check(s.model.network.description(), where);
  const json& mt = s.model.provenance.metrics;
  if (!mt.contains("s_T_um") || !mt["s_T_um"].is_number())
    throw std::runtime_error(where + ": provenance has no s_T_um (the s_T its gate was trained "
                             "for); train it with neuroservo train cerebellum");
  evaluation::LoopFiles files;
  if (!o.rig.empty()) files.rig = o.rig;
  if (!o.gains.empty()) files.gains = o.gains;
  const evaluation::DeploymentConfig dep = evaluation::load_deployment(files);
  s.world.loop = dep.loop;
  s.world.loop.record_trace = false;
  s.world.scenario = dep.scenario;
  s.world.task = dep.loop.task;
  s.world.dt = dep.loop.gains.dt;
  s.gains = dep.loop.gains;
  const double s_T = mt["s_T_um"].get<double>();
  if (std::abs(s_T - s.world.task.s_T) > 1e-9)
    throw std::runtime_error(where + " was trained for s_T = " + std::to_string(s_T) +
                             " um (its gate neuron's weights encode it); the rig config '" +
                             files.rig + "' has task.s_T = " + std::to_string(s.world.task.s_T));
  // γ_c: the weight `neuroservo tune repulsion` minimised eq. 7 with (its default), unless given.
  if (!o.gamma_c_given) o.ppo.gamma_c = control::RepulsionTuningOptions{}.gamma_c;
  s.gamma_c_source = o.gamma_c_given ? "--gamma-c" : "the repulsion tuner's (neuroservo tune repulsion)";
  return s;
}

void print_row(const evaluation::PpoEvalRow& r) {
  std::printf("| %s | %d / %d | %.2f | %.2f | %.2f | %d / %d | %.4f |\n", r.policy.c_str(),
              r.intruded, r.episodes, r.mean_depth, r.mean_deeper, r.mean_steps_inside,
              r.collision_steps, r.collision_episodes, r.mean_return);
}

json row_json(const evaluation::PpoEvalRow& r) {
  return {{"policy", r.policy}, {"episodes", r.episodes}, {"intruded", r.intruded},
          {"mean_depth_um", r.mean_depth}, {"mean_past_entry_um", r.mean_deeper},
          {"mean_steps_inside", r.mean_steps_inside},
          {"collision_steps", r.collision_steps}, {"collision_episodes", r.collision_episodes},
          {"mean_return", r.mean_return}, {"aborted", r.aborted}};
}

void print_table(const CerebellumPpoOptions& o, const std::vector<evaluation::PpoEvalRow>& rows) {
  std::printf("\nheld-out episodes: env %s, --eval-seed %llu (never trained on), %d episodes, "
              "deterministic policies (the mean)\n",
              evaluation::kPpoEnvs[size_t(o.env)].c_str(),
              static_cast<unsigned long long>(o.eval_seed), o.eval_episodes);
  std::printf("| policy | intruded | mean depth um | past entry um | steps inside | "
              "collisions (steps / episodes) | mean return |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
  for (const auto& r : rows) print_row(r);
  for (const auto& r : rows)
    if (r.aborted > 0)
      std::printf("%s: %d episode(s) ended early (an axis along a view axis: the loop's features "
                  "and the planner's angle Jacobian undefined)\n",
                  r.policy.c_str(), r.aborted);
  std::printf("depth: mean max(0, s_T - min r); past entry: mean max(0, r where the policy "
              "first acted - min r); steps inside: mean steps with r <= s_T; collisions: "
              "steps / episodes with %s; return: mean sum of rewards (units of s_T^2), all over "
              "the intruded episodes\n",
              o.env == evaluation::PpoEnv::loop ? "the true shapes touching" : "r < 1 um");
  std::fflush(stdout);
}

void progress(const evaluation::PpoIterationReport& r) {
  std::fprintf(stderr,
               "iteration %3ld/%ld  episodes %ld (%ld intruded, %ld steps)  return %.4f  depth "
               "%.1f um  sigma [%.1f %.1f %.1f]  loss pi %.4f v %.5f mem %.5f  kl %.4f  clip %.2f"
               "%s  %.1f s\n",
               r.iteration, r.iterations, r.episodes, r.intruded, r.samples, r.mean_return,
               r.mean_depth, r.std_dev.size() > 0 ? r.std_dev[0] : 0.0,
               r.std_dev.size() > 1 ? r.std_dev[1] : 0.0, r.std_dev.size() > 2 ? r.std_dev[2] : 0.0,
               r.stats.policy_loss, r.stats.value_loss, r.stats.aux_loss, r.stats.approx_kl,
               r.stats.clip_fraction, r.seconds > 0 ? "" : "  (from the checkpoint)", r.seconds);
}

}  // namespace

std::string help() {
  return "PPO fine-tuning (--ppo, cerebellum): the --from model's network is the actor, a "
         "Gaussian policy N(tau~_decoded, diag sigma^2) with a learned log-sigma per axis; the "
         "critic is a 2-layer tanh MLP; clipped surrogate (--clip), GAE (--gamma, "
         "--gae-lambda). Episodes (--env): loop = the in-process loop with exact distances, the "
         "attraction planner tau_p1 alone driving crossing scenarios into s_T and the policy in "
         "the cerebellum's place (gateway: tau_p1 + tau_r); axis = random intrusions on the "
         "manipulator axis model (as eval control). An episode runs from the first step the "
         "cerebellum acts (its gate lets it through, r <= s_T) to the first it no longer acts "
         "(terminal), or is cut after --max-steps acting steps (bootstrapped). Reward of acting "
         "step t, eq. 7 scaled by 1/s_T^2: r_t = -[max(0, s_T - r_{t+1})^2 + gamma_c |tau_r,t|^2] "
         "/ s_T^2, r in um, tau_r,t = sat([-a_t; a_t; 0], tau_max) the sampled drive in um/s, "
         "gamma_c in s^2 (default 0.01, the weight neuroservo tune repulsion tuned the gains with), s_T the task's "
         "(the rig config's; it must be the model's). The memory outputs s~ are held to s_t by "
         "an auxiliary squared error (--memory-weight). A checkpoint OUT.ckpt is written after "
         "every iteration; --resume continues it and gives the model an uninterrupted run gives. "
         "At the end the held-out table (--eval-seed, --eval-episodes): before, after, teacher.";
}

void add_options(CLI::App& app, Options& o) {
  auto& p = o.ppo;
  auto add = [&](CLI::Option* opt) { o.added.push_back(opt); };
  add(app.add_option("--from", o.from, "--ppo: the trained model to fine-tune (module cerebellum)")
          ->check(CLI::ExistingFile));
  add(app.add_option("--episodes", p.episodes, "--ppo: training episodes in all")
          ->capture_default_str()
          ->check(CLI::Range(1L, 100000000L)));
  add(app.add_option("--episodes-per-iter", p.episodes_per_iteration,
                     "--ppo: episodes a PPO iteration collects before its update")
          ->capture_default_str()
          ->check(CLI::Range(1, 4096)));
  add(app.add_option("--env", o.env, "--ppo: loop (the in-process loop) or axis (random "
                                     "intrusions on the axis model)")
          ->capture_default_str()
          ->check(CLI::IsMember(evaluation::kPpoEnvs)));
  add(app.add_option("--max-steps", p.max_steps, "--ppo: acting steps before an episode is cut")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000)));
  add(app.add_option("--gamma-c", p.gamma_c, "--ppo: torque weight of eq. 7 [s^2] (default: "
                                             "0.01, neuroservo tune repulsion's)")
          ->check(CLI::NonNegativeNumber));
  add(app.add_option("--memory-weight", p.memory_weight,
                     "--ppo: weight of the s~ memory outputs' squared error")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber));
  add(app.add_option("--eval-seed", p.eval_seed, "--ppo: seed of the held-out episodes (not --seed)")
          ->capture_default_str());
  add(app.add_option("--eval-episodes", p.eval_episodes, "--ppo: held-out episodes")
          ->capture_default_str()
          ->check(CLI::Range(1, 100000)));
  add(app.add_option("--ppo-epochs", p.ppo.epochs, "--ppo: passes over an iteration's samples")
          ->capture_default_str()
          ->check(CLI::Range(1, 100)));
  add(app.add_option("--minibatch", p.ppo.minibatch, "--ppo: samples per Adam step")
          ->capture_default_str()
          ->check(CLI::Range(1, 65536)));
  add(app.add_option("--actor-lr", p.ppo.actor_lr, "--ppo: Adam rate of the SNN and log-sigma")
          ->capture_default_str()
          ->check(CLI::PositiveNumber));
  add(app.add_option("--critic-lr", p.ppo.critic_lr, "--ppo: Adam rate of the critic")
          ->capture_default_str()
          ->check(CLI::PositiveNumber));
  add(app.add_option("--init-std", p.ppo.init_std, "--ppo: initial sigma of each tau~ axis [um/s]")
          ->capture_default_str()
          ->check(CLI::PositiveNumber));
  add(app.add_option("--gamma", p.ppo.gamma, "--ppo: discount per control step")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1.0)));
  add(app.add_option("--gae-lambda", p.ppo.lambda, "--ppo: GAE lambda")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 1.0)));
  add(app.add_option("--clip", p.ppo.clip, "--ppo: epsilon of the clipped ratio")
          ->capture_default_str()
          ->check(CLI::Range(0.001, 0.999)));
  add(app.add_option("--entropy", p.ppo.entropy, "--ppo: entropy bonus weight")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber));
  add(app.add_option("--rig", o.rig, "--ppo: rig config (the task's s_T, tau_max; the loop's rig)")
          ->check(CLI::ExistingFile));
  add(app.add_option("--gains", o.gains, "--ppo: gains file (the teacher, dt)")
          ->check(CLI::ExistingFile));
}

int run(Options o, const std::string& module, const std::string& out, bool resume,
        std::uint64_t seed, int jobs, const std::string& command_line) {
  if (module != "cerebellum")
    throw std::runtime_error("--ppo: only the cerebellum has a PPO stage, not " + module);
  if (o.from.empty()) throw std::runtime_error("--ppo needs --from MODEL (a trained cerebellum)");
  for (const CLI::Option* opt : o.added)
    if (opt->get_name() == "--gamma-c") o.gamma_c_given = opt->count() > 0;
  auto& p = o.ppo;
  p.env = o.env == "axis" ? evaluation::PpoEnv::axis : evaluation::PpoEnv::loop;
  p.seed = seed;
  p.threads = jobs > 0 ? jobs : int(std::max(1u, std::thread::hardware_concurrency()));
  p.ppo.threads = p.threads;
  Setup s = prepare(o);
  p.validate();
  std::fprintf(stderr,
               "train cerebellum --ppo: %s (%ld trainable parameters, T = %d), env %s, %ld "
               "episodes in %ld iterations of %d, s_T = %g um, tau_max = %g, gamma_c = %g s^2 "
               "(%s), %d threads\n",
               o.from.c_str(), long(s.model.network.parameters().size()),
               s.model.network.steps(), o.env.c_str(), p.episodes,
               (p.episodes + p.episodes_per_iteration - 1) / p.episodes_per_iteration,
               p.episodes_per_iteration, s.world.task.s_T, s.world.task.tau_max, p.gamma_c,
               s.gamma_c_source.c_str(), p.threads);
  std::vector<evaluation::PpoEvalRow> rows;
  rows.push_back(evaluation::evaluate_ppo("before (" + o.from + ")", s.world, p,
                                          evaluation::network_policy(s.model.network,
                                                                     s.world.task.s_T)));
  std::fprintf(stderr, "held-out before: return %.4f, depth %.2f um (%d of %d intruded)\n",
               rows[0].mean_return, rows[0].mean_depth, rows[0].intruded, rows[0].episodes);
  snn::Network net = s.model.network;
  const auto t0 = std::chrono::steady_clock::now();
  const auto history =
      evaluation::fine_tune_cerebellum(net, s.world, p, out + ".ckpt", resume, progress);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rows.push_back(evaluation::evaluate_ppo("after (" + out + ")", s.world, p,
                                          evaluation::network_policy(net, s.world.task.s_T)));
  rows.push_back(evaluation::evaluate_ppo("teacher (eqs. 13-15)", s.world, p,
                                          evaluation::teacher_policy(s.gains, s.world.task)));

  snn::Provenance prov = s.model.provenance;
  prov.seed = seed;
  prov.created_utc.clear();
  prov.notes = command_line + " | PPO fine-tuning of " + o.from + " (" + s.model.provenance.notes +
               ")";
  json table = json::array();
  for (const auto& r : rows) table.push_back(row_json(r));
  json ppo = p.identity();
  ppo["from"] = o.from;
  ppo["episodes"] = p.episodes;
  ppo["iterations"] = long(history.size());
  ppo["gamma_c_source"] = s.gamma_c_source;
  ppo["eval_seed"] = p.eval_seed;
  ppo["eval_episodes"] = p.eval_episodes;
  ppo["held_out"] = table;
  ppo["wall_s_this_run"] = wall;
  ppo["reward"] = "-[max(0, s_T - r_{t+1})^2 + gamma_c |tau_r,t|^2] / s_T^2 per acting step";
  if (!history.empty()) {
    const auto& sd = history.back().std_dev;
    ppo["final_std"] = std::vector<double>(sd.data(), sd.data() + sd.size());
  }
  prov.metrics["ppo"] = ppo;
  snn::save_model(out, net, prov);
  print_table(p, rows);
  std::fprintf(stderr, "wrote %s (checkpoint %s.ckpt)\n", out.c_str(), out.c_str());
  return 0;
}

}  // namespace neuroservo::cli::train_ppo
