"""Many runs: the run cache, perturbation grids, sweeps, reproduction of the paper's figures, the
report, process pools."""
