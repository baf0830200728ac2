"""Finding and calling the `gyroflex` command."""

import os
import pathlib
import shutil
import subprocess
import sys


class GyroflexNotFound(RuntimeError):
    """No `gyroflex` executable in any of the places searched."""


def candidates():
    """The places searched, in order: `$GYROFLEX_BIN`, `PATH`, `sys.prefix/bin`."""
    found = []
    env = os.environ.get("GYROFLEX_BIN")
    if env:
        found.append(("$GYROFLEX_BIN", pathlib.Path(env)))
    on_path = shutil.which("gyroflex")
    found.append(("PATH", pathlib.Path(on_path) if on_path else None))
    found.append(("sys.prefix/bin", pathlib.Path(sys.prefix) / "bin" / "gyroflex"))
    return found


def find_executable():
    """The `gyroflex` executable; `GyroflexNotFound` names every place tried.

    A `$GYROFLEX_BIN` that is set but not an executable file is an error
    (not silently skipped): the user asked for that one.
    """
    tried = []
    for where, path in candidates():
        if path is not None and path.is_file() and os.access(path, os.X_OK):
            return path
        if where == "$GYROFLEX_BIN":
            raise GyroflexNotFound(f"$GYROFLEX_BIN={path} is not an executable file")
        tried.append(f"{where} ({path or 'no gyroflex on it'})")
    raise GyroflexNotFound(
        "no gyroflex executable found; tried "
        + ", ".join(tried)
        + ": install it with `bash scripts/install.sh PREFIX` or set $GYROFLEX_BIN"
    )


def build_fmu(model, out, executable=None):
    """Packages `model` (a model file path, or None for the built-in example)
    into the FMU `out` with `gyroflex build`; returns `out` as a Path.
    Raises `RuntimeError` with gyroflex's message when the build fails."""
    exe = pathlib.Path(executable) if executable else find_executable()
    out = pathlib.Path(out)
    args = [str(exe), "build"]
    if model is not None:
        args.append(str(model))
    args += ["-o", str(out)]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"gyroflex build failed: {done.stderr.strip()}")
    return out
