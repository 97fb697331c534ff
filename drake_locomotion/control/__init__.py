"""The whole-body controller's pure math (numpy only, no Drake systems): the split of a
net ground reaction force over the stance feet, the contact schedule of a horizon, and
the swing feet's way around pillars."""
