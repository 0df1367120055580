"""A model as a file: an Abaqus input deck or a VTU file for ParaView (``turnout model
export``), or its top view as a PNG (``turnout model plot``, the paper's Figure A1).

Both build the model from its name or file (with design overrides) and return a
:class:`ModelFile`: the model, the file's format and its path.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from turnout.errors import InputError
from turnout.fe.abaqus import write_deck
from turnout.fe.model import FEModel
from turnout.model import as_model
from turnout.plots import save_png
from turnout.plots.layout import PanelSpec, plot_layout
from turnout.validation import require_choice

EXPORT_FORMATS = {".inp": "abaqus", ".vtu": "vtk"}
"""The export formats by file suffix: an Abaqus input deck, a VTU file (ParaView)."""


@dataclass(frozen=True)
class ModelFile:
    """A file written of a model.

    Attributes:
        model: the model written (built from its name or file).
        format: ``abaqus``, ``vtk`` or ``png`` (the top view).
        path: the file.
    """

    model: FEModel
    format: str
    path: Path

    def summary(self) -> dict[str, Any]:
        """Model name, format, nodes, active dofs and the file (``--json``)."""
        return {
            "model": self.model.name,
            "format": self.format,
            "nodes": self.model.n_nodes,
            "active_dofs": self.model.dofs.n_dofs,
            "files": [str(self.path)],
        }


def export_model(
    model: str | FEModel,
    output: str | Path,
    *,
    overrides: Mapping[str, Any] | None = None,
    format: str | None = None,
) -> ModelFile:
    """Write ``model`` (a generator name, a .toml design or an Abaqus .inp deck, with design
    ``overrides``; or a model already built) to ``output`` as an Abaqus input deck
    (``format="abaqus"``: beams, bushings, node sets; reads back with ``load_model(PATH.inp)``)
    or a VTU file (``"vtk"``, for ParaView: beams, bushings, node ids); the format defaults to
    the one of the suffix of ``output`` (.inp, .vtu).

    >>> import tempfile, turnout
    >>> folder = tempfile.mkdtemp()
    >>> done = turnout.export_model("plain-line", f"{folder}/plain.inp", overrides={"length": 12.0})
    >>> done.format, done.path.name
    ('abaqus', 'plain.inp')
    >>> turnout.model_info(str(done.path)) == turnout.model_info(done.model)
    True
    """
    path = Path(output)
    if format is None:
        if path.suffix.lower() not in EXPORT_FORMATS:
            allowed = f"abaqus or vtk, named or from the suffix of {path.name} (.inp, .vtu)"
            raise InputError("format", None, allowed)
        format = EXPORT_FORMATS[path.suffix.lower()]
    require_choice("format", format, EXPORT_FORMATS.values())
    built = as_model(model, overrides)
    if format == "abaqus":
        written = write_deck(built, path)
    else:
        from turnout.results.vtk import write_model_vtk  # lazily: meshio only where wanted

        written = write_model_vtk(built, path)
    return ModelFile(built, format, Path(written))


def plot_model(
    model: str | FEModel,
    output: str | Path,
    *,
    overrides: Mapping[str, Any] | None = None,
    panels: Sequence[PanelSpec] | Literal["auto"] | None = "auto",
) -> ModelFile:
    """The top view of ``model`` (name or file with design ``overrides``, or a model already
    built): rails (named, one colour each), sleepers and named nodes, as a PNG in ``output``.
    ``panels``: ``"auto"`` (a turnout's switch and crossing panels, the paper's Figure A1; any
    other model whole), None (the whole model), or panel names (``switch``, ``crossing``,
    ``all``) and (x0, x1) ranges [m] (:func:`turnout.plots.layout.plot_layout`).

    >>> import tempfile, turnout
    >>> done = turnout.plot_model("plain-line", f"{tempfile.mkdtemp()}/layout.png",
    ...                           overrides={"length": 12.0}, panels=[(2.0, 6.0)])
    >>> done.format, done.path.read_bytes()[:4]
    ('png', b'\\x89PNG')
    """
    built = as_model(model, overrides)
    figure = plot_layout(built, panels=panels)
    return ModelFile(built, "png", save_png(figure, output))
