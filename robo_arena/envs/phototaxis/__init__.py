"""phototaxis_v0: Khepera-like robots seek a light among random obstacles (seed 001)."""
