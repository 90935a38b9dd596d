"""Element kernels, mass, forces, assembly, constraints, loads and solvers."""
