"""Physical constants in the units the detector materials use (from :mod:`scipy.constants`)."""
from scipy import constants as C

EV = C.electron_volt  # J per eV
HC_EV_M = C.h * C.c / EV  # eV m  (1.23984e-6)
K_EV = C.k / EV  # eV / K
