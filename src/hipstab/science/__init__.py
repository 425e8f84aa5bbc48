"""The dissertation's laws: surface remodeling (eqs. 5-6), interlock friction (eqs. 7-8), stimuli."""
