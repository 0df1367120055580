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
:mod:`turnout._version`. This package itself is the façade on top of all.

Coordinates follow the reference paper: x along the track, y lateral, z vertical positive
downwards. SI units throughout.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("turnout")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"
