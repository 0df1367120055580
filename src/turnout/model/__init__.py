"""Model building: design parameters → :class:`turnout.fe.model.FEModel` (third stage), and a
model's key figures (:func:`model_info`)."""

from turnout.model.info import ModelInfo, model_info, track_length
from turnout.model.plain_line import build_plain_line
from turnout.model.registry import GENERATORS, as_model, load_model, parse_override
from turnout.model.turnout import build_turnout

__all__ = [
    "GENERATORS",
    "ModelInfo",
    "as_model",
    "build_plain_line",
    "build_turnout",
    "load_model",
    "model_info",
    "parse_override",
    "track_length",
]
