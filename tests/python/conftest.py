"""Shared fixtures of the fmpy tests: the packaged FMU of an example model.

`scripts/test-all.sh` packages every `models/*.toml` into
`$GYROFLEX_FMU_DIR`; run alone, a test packages what it needs with
`$GYROFLEX_BIN` (default `target/release/gyroflex`) into a session folder,
once per model.
"""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def packaged_fmu(tmp_path_factory):
    """`packaged_fmu("bus_4vscmg_servo")` -> the path of that model's FMU."""
    given = os.environ.get("GYROFLEX_FMU_DIR")
    built = {}

    def fmu(model):
        if given and (pathlib.Path(given) / f"{model}.fmu").is_file():
            return pathlib.Path(given) / f"{model}.fmu"
        if model not in built:
            b = pathlib.Path(os.environ.get("GYROFLEX_BIN", ROOT / "target" / "release" / "gyroflex"))
            out = tmp_path_factory.mktemp("fmus") / f"{model}.fmu"
            subprocess.run([b, "build", ROOT / "models" / f"{model}.toml", "-o", out], check=True)
            built[model] = out
        return built[model]

    return fmu


@pytest.fixture(scope="session")
def gyroflex_bin():
    """The gyroflex executable: `$GYROFLEX_BIN`, default target/release/gyroflex."""
    return pathlib.Path(os.environ.get("GYROFLEX_BIN", ROOT / "target" / "release" / "gyroflex"))
