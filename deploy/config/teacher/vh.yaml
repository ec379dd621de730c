backend: teacher
calibration: ../calibration.yaml
direction: exact
