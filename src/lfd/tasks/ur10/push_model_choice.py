"""Which push model ``push-to`` plans with per object and surface, chosen once from the held-out scores.

The rule (:func:`best_plannable_kind`): among the candidate models the planners can query, the push-frame
models without the object's yaw (the planners predict pushes from positions they have not seen, so no yaw
is known there), take the one with the lowest RMSE on the pair's held-out test set
(``experiments/push_heldout.py``: trained on one seeded dataset, scored once on another). The result is
:data:`PUSH_TO_MODEL_KIND`; a test checks it against the committed scores
(``docs/results/data/push_heldout.json``). Closed-loop results play no part in it.

The model ``push-to`` then loads has that kind and the push-frame features with the push length as an
input, fitted to the push-to collections (2-12 cm pushes, short ones and nudges), as the linear default is.
Both kinds carry a predictive standard deviation (the GP's; the linear model's ordinary least-squares one),
which the planners use (:mod:`lfd.plan.push_spread`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from lfd.errors import InvalidInputError

#: The held-out candidates the planners can use: (kind, features) as ``push_heldout.json`` names them.
PLANNABLE_CANDIDATES = ("linear/push-frame", "gp/push-frame")

#: The rule's choice on the held-out scores (brick, duck: the GP; ball: linear, which the GP does not beat on
#: a ball that rolls the same whatever the start).
PUSH_TO_MODEL_KIND: dict[str, str] = {
    "brick_wood": "gp", "brick_rubber": "gp", "duck_wood": "gp", "duck_rubber": "gp",
    "ball_wood": "linear", "ball_rubber": "linear",
}


def best_plannable_kind(pair_scores: Mapping[str, Any]) -> str:
    """The model kind (``linear`` or ``gp``) with the lowest held-out RMSE among :data:`PLANNABLE_CANDIDATES`,
    from one pair's entry of ``push_heldout.json`` (``{"models": {"gp/push-frame": {"rmse_m": ...}, ...}}``)."""
    models = pair_scores.get("models", {}) if isinstance(pair_scores, Mapping) else {}
    scored = {c: float(models[c]["rmse_m"]) for c in PLANNABLE_CANDIDATES
              if isinstance(models.get(c), Mapping) and "rmse_m" in models[c]}
    if not scored:
        raise InvalidInputError(f"held-out scores: expected an RMSE for {' or '.join(PLANNABLE_CANDIDATES)}, "
                                f"got models {sorted(models)}")
    return min(scored, key=lambda c: (scored[c], c)).split("/")[0]


def push_to_model_kind(object_name: str, surface: str) -> str:
    """:data:`PUSH_TO_MODEL_KIND` of the pair (``linear`` for a pair without held-out scores)."""
    return PUSH_TO_MODEL_KIND.get(f"{object_name}_{surface}", "linear")


__all__ = ["PLANNABLE_CANDIDATES", "PUSH_TO_MODEL_KIND", "best_plannable_kind", "push_to_model_kind"]
