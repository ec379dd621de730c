max_steps: 400
goal_tolerance_px: 2.0
goal_tolerance_rad: 0.02
settle_steps: 3
