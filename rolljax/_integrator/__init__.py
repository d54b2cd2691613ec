"""The integrator behind every drive: fixed-step RK4 in ``lax.scan`` (the default) and the Dormand-Prince 5(4)
pair with step-size control and dense output (``rtol``/``atol``)."""
