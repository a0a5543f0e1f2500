"""The finite-element pieces every method shares: the mesh and its ids, the channel problem (spaces,
named boundary conditions, sampling operators), the weak forms, MPI helpers and health checks."""
