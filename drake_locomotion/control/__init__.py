"""The whole-body controller's pure math: the split of a net ground reaction force over
the stance feet, and the swing feet's paths (numpy only, no Drake systems)."""
