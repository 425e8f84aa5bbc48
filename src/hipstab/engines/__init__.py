"""Numerical engines that know nothing of bone: BEM (``bem``), FEM (``fem``), contact (``contact``)."""
