"""The QP backends by name: every MPC of a bank is built through :func:`make_mpc`.

``"sparse"`` (``qp.LinearMpc``: predicted states as variables, OSQP's MPC example) and
``"condensed"`` (``condensed.CondensedMpc``: predictions eliminated, ``Nc + 1`` variables)
solve the same problem (``artveh_mpc.problem``) and return the same result type.
"""
from __future__ import annotations

from artveh_model.params import VehicleParams

from .condensed import CondensedMpc
from .errors import MpcConfigError
from .problem import MpcBackend, MpcSettings, MpcWeights
from .qp import LinearMpc

__all__ = ["BACKENDS", "DEFAULT_BACKEND", "resolve_backend", "make_mpc"]

BACKENDS: dict[str, type[MpcBackend]] = {"sparse": LinearMpc, "condensed": CondensedMpc}

#: The backend when neither the caller nor the scenario (``controller.backend``) names one.
DEFAULT_BACKEND = "condensed"


def resolve_backend(name: str | None) -> str:
    """The backend name to use: ``name``, or :data:`DEFAULT_BACKEND` for None.

    Raises:
        MpcConfigError: An unknown name.
    """
    key = DEFAULT_BACKEND if name is None else name
    if key not in BACKENDS:
        raise MpcConfigError(f"backend must be one of {sorted(BACKENDS)}, got {name!r}")
    return key


def make_mpc(
    backend: str | None,
    v: float,
    beta: float,
    alpha: float,
    p: VehicleParams,
    weights: MpcWeights,
    settings: MpcSettings,
    variant: str = "paper_c",
) -> MpcBackend:
    """One MPC of backend ``backend`` linearised at speed v [m/s] and slip (beta, alpha) [rad]."""
    return BACKENDS[resolve_backend(backend)].from_error_model(v, beta, alpha, p, weights, settings, variant)
