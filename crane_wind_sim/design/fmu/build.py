"""Building the FMU: `crane-wind-sim fmu OUT.fmu` (pythonfmu's builder on slave.py).

The FMU holds a two-line model script whose class derives from slave.CraneWindSimSlave, the
resolved parameter file, and pythonfmu's prebuilt FMI binaries (linux64, win64: no compiler is
needed). It runs where a Python with crane_wind_sim installed can be loaded (needsExecutionTool).
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path

from ... import config
from ...errors import FmuError

PARAMETER_FILE = 'crane_wind_sim_parameters.yaml'
"""The baked parameter file's name in the FMU's resources."""

MODEL_NAME = 'CraneWindSim'
"""The FMU's model name and model identifier (binaries/<platform>/CraneWindSim.so)."""

# pythonfmu 0.7.0's FMI wrapper (PySlaveInstance.cpp, findClass) releases one reference to the
# model module's namespace that it does not own, at every instantiation: at the second instance
# in a process the namespace is gone ("module has no attribute ...", PythonFMU issue #228), and a
# host that finalises Python frees it twice. The model takes that reference back as it is made
# (its methods' globals keep the namespace alive in between).
_SCRIPT = f'''"""The crane_wind_sim FMU's model: crane_wind_sim.design.fmu.slave.CraneWindSimSlave."""

import ctypes

from crane_wind_sim.design.fmu.slave import CraneWindSimSlave


class {MODEL_NAME}(CraneWindSimSlave):
    """The simulator with the parameters baked into this FMU's resources."""

    def __init__(self, **kwargs):
        """Take back the reference to this namespace that pythonfmu's wrapper released (see build.py)."""
        if kwargs.get("instance_name") != "dummyInstance":  # not the builder's own instance
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))
        super().__init__(**kwargs)
'''


def build_fmu(out: str | Path, *, param_files: Sequence[str | Path] = (), overrides: Sequence[str] = (),
              overwrite: bool = False) -> Path:
    """Build the FMI 2.0 co-simulation FMU with these parameters baked in; return its path.

    Raises:
        ParameterError: A bad parameter file or override.
        FmuError: out is not a .fmu path, exists (without overwrite), or the build failed.
    """
    from pythonfmu.builder import FmuBuilder

    out = Path(out)
    if out.suffix != '.fmu':
        msg = f'{out}: an FMU file name must end in .fmu'
        raise FmuError(msg)
    if out.exists() and not overwrite:
        msg = f'{out}: exists already (--overwrite replaces it)'
        raise FmuError(msg)
    values = config.resolve(list(param_files), list(overrides))
    config.to_sim_params(values)  # refuse inconsistent parameters now, not inside the FMU
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix='crane_wind_sim_fmu_') as tmp:
        work = Path(tmp)
        script = work / f'{MODEL_NAME}.py'
        script.write_text(_SCRIPT, encoding='utf-8')
        params = work / PARAMETER_FILE
        params.write_text(config.dump_param_file(values), encoding='utf-8')
        partial = out.with_name(f'.{out.stem}.partial.fmu')
        try:
            FmuBuilder.build_FMU(script, dest=partial, project_files=[params])
        except Exception as exc:  # noqa: BLE001 - pythonfmu raises assorted types; one line names it
            partial.unlink(missing_ok=True)
            msg = f'{out}: building the FMU failed: {exc}'
            raise FmuError(msg) from None
        partial.replace(out)
    return out
