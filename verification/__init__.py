"""Verification studies and benchmarks of fem_mooring (MMS, analytic checks, benches)."""
