"""Many runs of a case: parametric sweeps (and ensembles)."""
