"""turnout — dynamic vehicle–track interaction in railway switches and crossings.

Stages, in the one direction data flows: a module imports from its own stage, from earlier
stages and from the base modules, never from a later stage, and no module imports itself round
a cycle (``tests/test_architecture.py`` checks both):

1. :mod:`turnout.design`: design parameters (validated dataclasses, TOML);
2. :mod:`turnout.fe`: the FE model container (``FEModel``), elements, dof map, assembly,
   compiled sparse LDLᵀ, Hermite load mapping, Abaqus decks in and out;
3. :mod:`turnout.model`: the generators, design → ``FEModel``;
4. :mod:`turnout.analysis`: static stiffness, receptance, eigenmodes;
5. :mod:`turnout.track`: the track formulations;
6. :mod:`turnout.vehicle` and :mod:`turnout.contact`: the vehicle, and the wheel–rail contact
   with the turnout's rail sections; neither imports the other;
7. :mod:`turnout.simulation`: cases and the coupled loop;
8. :mod:`turnout.results`: netCDF and VTK files;
9. :mod:`turnout.plots`: figures;
10. :mod:`turnout.report`: ``turnout compare``'s runs and report;
11. :mod:`turnout.api`: the Python façade (Simulation, Result, Study);
12. the command line: :mod:`turnout.cli` and its ``cli_*`` modules.

Base modules, usable by every stage and importing no stage: :mod:`turnout.errors`,
:mod:`turnout.validation`, :mod:`turnout.atomic`, :mod:`turnout.cache`, :mod:`turnout.progress`,
:mod:`turnout.jit_cache`, :mod:`turnout._version`. This package itself is the façade on top of all.

Coordinates follow the reference paper: x along the track, y lateral, z vertical positive
downwards. SI units throughout.
"""

from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING

from turnout import api as _api
from turnout import jit_cache as _jit_cache

_jit_cache.ensure_consistent()  # before any compiled function is loaded from numba's cache
_jit_cache.guard_numba_cache()  # a damaged numba cache entry is compiled again, not a crash

try:
    __version__ = version("turnout")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

# -- the Python API, loaded on first use (`import turnout` stays light) ---------------------------
_EXPORTS = {
    "load_case": "turnout.simulation.case",
    "Case": "turnout.simulation.case",
    "FORMULATIONS": "turnout.track.registry",
    "load_model": "turnout.model",
    "model_info": "turnout.model",
    "assemble": "turnout.fe.assembly",
    "point_map": "turnout.fe.interpolation",
    "stiffness_along": "turnout.analysis.static",
    "receptance": "turnout.analysis.receptance",
    "frequency_grid": "turnout.analysis.receptance",
    "receptance_at": "turnout.analysis.points",
    "node_point": "turnout.analysis.points",
    "eigenmodes_below": "turnout.analysis.modal",
    "count_eigenvalues_below": "turnout.analysis.modal",
    **_api.NAMES,  # Simulation, Result, Study, …, the analyses as files
}

__all__ = [
    "FORMULATIONS",
    "Case",
    "Result",
    "Simulation",
    "Study",
    "StudyResult",
    "__version__",
    "analyse",
    "analyse_modes",
    "analyse_moving_load",
    "analyse_receptance",
    "analyse_stiffness",
    "assemble",
    "compare_receptance",
    "contact_patch",
    "count_eigenvalues_below",
    "eigenmodes_below",
    "export_model",
    "frequency_grid",
    "load_case",
    "load_model",
    "model_info",
    "node_point",
    "plot_model",
    "point_map",
    "receptance",
    "receptance_at",
    "stiffness_along",
]

if TYPE_CHECKING:  # the names as a type checker sees them (at run time: __getattr__ below)
    from turnout.analysis.modal import count_eigenvalues_below, eigenmodes_below
    from turnout.analysis.points import node_point, receptance_at
    from turnout.analysis.receptance import frequency_grid, receptance
    from turnout.analysis.static import stiffness_along
    from turnout.api.analyses import (
        analyse,
        analyse_modes,
        analyse_receptance,
        analyse_stiffness,
        compare_receptance,
    )
    from turnout.api.contact import contact_patch
    from turnout.api.model import export_model, plot_model
    from turnout.api.moving_load import analyse_moving_load
    from turnout.api.result import Result
    from turnout.api.simulation import Simulation
    from turnout.api.study import Study, StudyResult
    from turnout.fe.assembly import assemble
    from turnout.fe.interpolation import point_map
    from turnout.model import load_model, model_info
    from turnout.simulation.case import Case, load_case
    from turnout.track.registry import FORMULATIONS


def __getattr__(name: str) -> object:
    if name in _EXPORTS:
        import importlib

        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value  # later look-ups are plain attribute reads
        return value
    raise AttributeError(f"module 'turnout' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
