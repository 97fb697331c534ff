"""Figures (matplotlib, PNG) and Meshcat scenes of plans, runs and environments."""
