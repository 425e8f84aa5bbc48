"""Defaults of the local simulation that the command line shows in its help (numpy-free, so
``hipstab --help`` loads no numerical library); :mod:`hipstab.local` re-exports them."""

SAMPLING_DEPTH_MM = 0.0025
"""Default d_s (mm), chosen by the study in docs/reproduction.md: from 10 to 5 to 2.5 to
1.25 µm the slot's Table 1 rows without a corner cavity move by ≤ 16, ≤ 6, ≤ 3 µm, and the
screw's final h_b at σy −20/−25 MPa by ≤ 1.6% between 2.5 and 1.25 µm (5 µm: Table 1
X_i 0.01 stalls at X_b 0.010, the lazy zone reached at the sampling point)."""
