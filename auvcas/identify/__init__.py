"""System identification: a vehicle's coefficients from its own logs (multiple shooting + IPOPT)."""
