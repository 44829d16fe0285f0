"""Physical constants, each defined once (the bottom layer of `models`: no imports).

* ``STANDARD_GRAVITY`` g_n = 9.80665 m/s^2, the standard acceleration of gravity, exact by definition
  (3rd CGPM 1901; BIPM, "The International System of Units", 9th ed. 2019; ISO 80000-3). Every weight,
  every gravity vector in base axes and the deep-water dispersion relation omega^2 = g k use it.
* ``SEA_WATER_DENSITY`` rho = 1025 kg/m^3, the sea water density of Journee & Massie, "Offshore
  Hydromechanics" (2001), used for the hydrostatics and hydrodynamics of the vessel.
"""

STANDARD_GRAVITY = 9.80665    # m/s^2
SEA_WATER_DENSITY = 1025.0    # kg/m^3
