"""The double pole's physics (Wieland 1991, as Stanley's NEAT pole2 code and
Gomez's ESP code have it): the constants that both lab/double_pole.py's numpy
step and lab/double_pole_compiled.py's compiled one use."""

import numpy as np

GRAVITY = -9.8
CART_MASS = 1.0
POLE1_MASS = 0.1
POLE2_MASS = 0.01
POLE1_HALF_LENGTH = 0.5
POLE2_HALF_LENGTH = 0.05
POLE_FRICTION = 0.000002
FORCE_MAGNITUDE = 10.0
TAU = 0.01
RK4_STEPS_PER_ACTION = 2
TRACK_LIMIT = 2.4
ANGLE_LIMIT = 0.628329

# The two poles' constants as columns, so that one numpy call serves both.
POLE_MASS = np.array([[POLE1_MASS], [POLE2_MASS]])
POLE_HALF_LENGTH = np.array([[POLE1_HALF_LENGTH], [POLE2_HALF_LENGTH]])
POLE_ML = POLE_HALF_LENGTH * POLE_MASS
POLE_075_MASS = 0.75 * POLE_MASS
