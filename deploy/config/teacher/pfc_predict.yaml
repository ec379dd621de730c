# One ensemble member; the launch passes --member N (member index selects order and history).
backend: teacher
horizon: 3
