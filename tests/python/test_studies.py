"""The studies of impactkit from Python (certify, check, montecarlo, ...): added by their own
change (docs/python.md)."""
