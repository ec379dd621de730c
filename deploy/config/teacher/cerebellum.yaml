backend: teacher
gains: ../../../config/control/gains.yaml
