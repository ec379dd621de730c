backend: teacher
members: 3
horizon: 3
deadline_s: 0.2           # below pfc_plan's deadline_s
