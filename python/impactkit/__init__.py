"""impactkit from Python: linear Lagrangian systems with impacts and the collision-time observer.

The functions wrap the C++ libraries directly (no CLI subprocess), with numpy arrays in and out
and the CLI's options as keyword arguments (snake_case of the flag names, same defaults, same
validation). docs/python.md has the tour and the table of CLI commands to functions.

    import impactkit
    system = impactkit.System.example("double-mass")
    run = impactkit.observe(system, t_end=50)        # the observer of Section 7
    run.t, run.V, run.summary["V_end"]

Errors: bad input raises impactkit.InputError (a ValueError; .field names the keyword),
a numerical failure impactkit.NumericalError (a RuntimeError), an I/O failure impactkit.IoError
(an OSError). Long calls release the GIL, take progress=callable(done, total) and honour Ctrl-C
(KeyboardInterrupt; with out=DIR the directory is left whole, summary.json "interrupted").
"""

from ._impactkit import *  # noqa: F401,F403
from ._impactkit import __version__  # noqa: F401
from . import _impactkit as _ext

__all__ = [name for name in dir(_ext) if not name.startswith("_")]
