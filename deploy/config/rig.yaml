# Simulated rig for the local demo: lockstep, frames binned 4x (612x512) so two cores keep up.
mode: lockstep
period_s: 0.05          # one control step = 50 ms of simulated time (T = 50 SNN steps of 1 ms)
steps: 0                # run until stopped (the launch ends with the driver)
seed: 1
frames: true
command_timeout_s: 0.5
max_command_age: 2      # realtime only: a command > 2 periods old is refused and the stages halt
rig:
  cameras:
    - {downscale: 4}
    - {downscale: 4}
