"""Reactive motion planning (paper Sec. 4): the vector field guidance of Eq. (22-25)
that turns the long-term CoM trajectory into the desired velocities of the MPC."""
