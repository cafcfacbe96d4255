"""The master's analyses on the unit libraries: static aeroelastic equilibrium, trim, mass
properties, linear stability and response."""
