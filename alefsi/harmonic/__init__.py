"""The periodic state at finite amplitude by time-spectral harmonic balance: 2K+1 phases, the
spectral d/dt, Newton-Krylov preconditioned by the frequency-domain operators (A + i k B) of the
perturbation method, continuation in the load."""
