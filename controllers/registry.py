"""``create(name, model=None, **gains)`` and ``names()``: the controllers ``simulate`` knows by name."""

from __future__ import annotations

from typing import Any

from controllers.adaptive import AdaptiveSlotineLi
from controllers.base import Controller
from controllers.cascaded import Cascaded
from controllers.rbf_nn import RbfNeuralNetwork
from plant.parameters import ODIN, OdinParameters

#: name -> (class, default options, whether it takes the vehicle model, one-line description)
REGISTRY: dict[str, tuple[type[Controller], dict[str, Any], bool, str]] = {
    "cascaded": (
        Cascaded,
        {"filtered": True},
        True,
        "the paper's: filtered backstepping (Eq. 4) + SMC (Eqs. 5-9)",
    ),
    "backstepping-smc": (Cascaded, {"filtered": False}, True, "Eq. 2 without the shunting filter + SMC"),
    "adaptive": (AdaptiveSlotineLi, {}, True, "Slotine & Li adaptive controller (Eqs. 24-25)"),
    "rbf-nn": (RbfNeuralNetwork, {}, False, "RBF neural-network controller, zero initial weights (Eq. 26)"),
}


def names() -> list[str]:
    """Every registered controller name."""
    return list(REGISTRY)


def describe() -> dict[str, str]:
    """name -> one-line description."""
    return {name: entry[3] for name, entry in REGISTRY.items()}


def create(name: str, model: OdinParameters | None = None, **options: Any) -> Controller:
    """The controller registered as ``name``; model-based ones use ``model`` (default: Odin's nominal)."""
    if name not in REGISTRY:
        raise KeyError(f"unknown controller {name!r}; valid names: {', '.join(REGISTRY)}")
    cls, defaults, takes_model, _ = REGISTRY[name]
    settings = {**defaults, **options}
    if takes_model:
        settings["model"] = ODIN if model is None else model
    controller = cls(**settings)
    controller.name = name
    return controller
