# Simulated rig of a calibration run: lockstep, default start poses (no scenario), frames binned 4x
# (612x512) like the teacher loop, so the result is in the px of the frames v1 sees there.
mode: lockstep
period_s: 0.05            # must equal `neuroservo calibrate --period-s`
steps: 0                  # run until the launch ends (calibrate is its main service)
seed: 1
frames: true
command_timeout_s: 2.0    # re-publish a step after this long without its command (loaded hosts)
rig:
  cameras:
    - {downscale: 4}
    - {downscale: 4}
