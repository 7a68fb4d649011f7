"""The simulated world, shared sensors, perturbations, the honesty audit and run records."""
