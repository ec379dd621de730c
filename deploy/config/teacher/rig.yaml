# Simulated rig of the teacher loop: lockstep (deterministic), frames binned 4x (612x512), a seeded
# scenario (start and goal sampled; most episodes cross the too-close region on a straight path).
mode: lockstep
period_s: 0.05            # one control step = 50 ms of simulated time (gains.yaml dt)
steps: 0                  # the episode monitor ends the launch
seed: 1
frames: true
command_timeout_s: 2.0    # re-publish a step after this long without its command (loaded hosts)
max_command_age: 2        # realtime only (deploy/soak.yaml): refuse a command > 2 periods old, halt
rig:
  cameras:
    - {downscale: 4}
    - {downscale: 4}
scenario:
  seed: 1
  episode: 0
task:
  s_T: 400
  tau_max: 2000
