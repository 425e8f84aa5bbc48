"""Every hook of hipstab, declared once (the plugin boundary).

Hooks are called with keyword arguments only; an implementation may accept a subset of
the arguments. Collecting hooks (``hipstab_*_models``, ``hipstab_stimulus_functions``)
return a list or dict from each plugin and all results are merged; observer hooks return
nothing; a wrapper implementation (``@hookimpl(wrapper=True)`` + ``yield``) runs around the
others.

A plugin module declares ``HIPSTAB_API_VERSION``; the registry refuses a plugin whose
version differs from :data:`API_VERSION`.
"""

from __future__ import annotations

import pluggy

PROJECT = "hipstab"
API_VERSION = 1
"""Version of this hook set. Raise it when a hook's contract changes incompatibly."""

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


# --- model providers ---------------------------------------------------------------


@hookspec
def hipstab_local_models():
    """Return a list of local interface model classes (all results collected).

    Each class satisfies :class:`hipstab.protocols.LocalInterfaceModel` (the front as one
    Free "AB" segment per element; optional members in ``OPTIONAL_LOCAL_MEMBERS``): it has
    ``name`` and ``version`` class attributes and its parameters are attrs fields with
    defaults and declared ranges (``hipstab.plugin.param``). Registration checks the members
    and ranges (:func:`hipstab.contract.model_problems`); ``hipstab.testing.check_local_model``
    checks the rest.
    """


@hookspec
def hipstab_global_models():
    """Return a list of global model classes (all results collected).

    Each class satisfies :class:`hipstab.globalmodel.protocol.GlobalModel`; its surfaces
    carry roles (``SURFACE_ROLES``); its optional abilities are declared in ``capabilities``
    (:data:`hipstab.contract.GLOBAL_CAPABILITIES`), which registration checks against its
    members; ``hipstab.testing.check_global_model`` checks it.
    """


@hookspec
def hipstab_stimulus_functions():
    """Return a dict ``{name: function}`` of remodeling stimuli (all results collected).

    ``function(strain_amplitude, stress_amplitude, factor) -> S`` with strain components
    (..., 3) plane ``(exx, eyy, exy)`` or (..., 4) axisymmetric ``(err, ezz, erz, ett)``,
    stress in MPa; returns the dimensionless stimulus S (same units as S0±).
    """


# --- feedback observers -------------------------------------------------------------


@hookspec
def hipstab_run_start(case, out):
    """Observe the start of a feedback run (``case``: the Case, ``out``: run directory Path).

    Returns nothing.
    """


@hookspec
def hipstab_iteration(state):
    """Observe one finished feedback iteration (``state``: the iteration record, read-only).

    Returns nothing. History writer, VTU writer and progress bar attach here; a write to
    the record raises (it is what the history writer stores).
    """


@hookspec
def hipstab_run_end(summary):
    """Observe the end of a feedback run (``summary``: the dict written to summary.json).

    Returns nothing.
    """
