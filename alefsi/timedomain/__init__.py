"""The time-domain method: time schemes, Newton solvers, quasi-direct coupling, the time loop,
checkpoints and the published scripts' per-step files."""
