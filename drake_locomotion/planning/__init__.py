"""The long-term planner: one program over the point-mass model (paper Sec. 3)."""
