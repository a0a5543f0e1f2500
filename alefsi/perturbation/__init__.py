"""The O(beta) perturbation method: the periodic primary state and the streaming mean from two
linear solves of the time-domain residual, no time steps."""
