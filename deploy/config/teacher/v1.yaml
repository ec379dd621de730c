backend: teacher
calibration: ../calibration.yaml
