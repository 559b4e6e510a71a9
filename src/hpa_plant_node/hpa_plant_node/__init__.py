"""Plant simulator node: the HPA arm, hydraulics, operator and environment."""
