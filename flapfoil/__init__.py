"""flapfoil: a ship in irregular head seas with a flapping-foil bow thruster.

The physics lives in :mod:`flapfoil.models` (repository folder ``models/``),
the FMI 2.0 units in :mod:`flapfoil.fmus` (``fmus/``) and the co-simulation
master, scenarios and command line in :mod:`flapfoil.orchestrator`
(``orchestrator/``).
"""

__version__ = "0.1.0"
