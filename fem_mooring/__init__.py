"""fem_mooring: discontinuous Galerkin mooring-cable dynamics in FEniCSx with PETSc TS.

The cable (paper Eqs. 1–2 of Palm & Eskilsson 2020) is a UFL form assembled by DOLFINx;
time stepping and nonlinear solves are PETSc's.  See ``docs/theory.md``.
"""

__version__ = "0.1.0"
