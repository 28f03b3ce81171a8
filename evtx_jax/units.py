"""Unit conversions at the edges. Inside the code everything is SI."""

import math

KMH_TO_MS = 1.0 / 3.6
RPM_TO_RADS = 2.0 * math.pi / 60.0
RADS_TO_RPM = 60.0 / (2.0 * math.pi)
J_TO_KWH = 1.0 / 3.6e6
DEG_TO_RAD = math.pi / 180.0
G_STANDARD = 9.81  # [m/s^2], the paper's Table 1 value
