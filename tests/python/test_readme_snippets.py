"""The README's two examples of driving the FMU, fmpy's and libcosim's, and the usage example
in the FMU's own documentation/index.html, run as written.

Each Python block under the README's sections "Using the FMU from Python (fmpy)" and "Using the
FMU from libcosim" runs in a fresh interpreter, with only the FMU's path replaced by the one
under test. Both drive the same excitation (810 rpm plus the 2nd engine order, 39.4 °C) at
1e-4 s steps for 0.5 s, so their smallest 1st-pair drive films must agree, each read as a user
would read it.
"""

from __future__ import annotations

import html
import re
import zipfile

import pytest

import conftest as c

README = c.ROOT / "README.md"
README_FMU = "'target/fmu/IdleRattle.fmu'"


def snippet(section: str) -> str:
    text = README.read_text()
    start = text.index(f"\n## {section}")
    end = text.index("\n## ", start + 1)
    blocks = re.findall(r"```python\n(.*?)```", text[start:end], flags=re.S)
    assert len(blocks) == 1, f"README section {section!r}: {len(blocks)} python blocks"
    code = blocks[0]
    assert README_FMU in code, f"README section {section!r} no longer loads {README_FMU}"
    return code.replace(README_FMU, repr(str(c.FMU_PATH)))


def run(code: str) -> str:
    done = c.run_python(code, timeout=300)
    assert done.returncode == 0, f"exit {done.returncode}:\n{done.stderr[-3000:]}"
    return done.stdout


@pytest.fixture(scope="module")
def fmpy_minimum(fmu_path) -> float:
    code = snippet("Using the FMU from Python (fmpy)") + (
        "\nimport numpy as _np"
        "\n_h = res['mesh[1].film_thickness'][1:]"
        "\nassert len(_h) == 5000, len(_h)"
        "\nprint('MIN', repr(float(_np.min(_h))))\n")
    out = run(code)
    return float(re.search(r"^MIN (\S+)$", out, flags=re.M).group(1))


def test_the_fmpy_example_runs(fmpy_minimum):
    c.physics_check(0.0 < fmpy_minimum < 150e-6,
                    f"smallest 1st-pair film {fmpy_minimum} m: positive, below the backlash")


def test_the_libcosim_example_runs_and_agrees_with_fmpys(fmu_path, fmpy_minimum):
    out = run(snippet("Using the FMU from libcosim (Open Simulation Platform)"))
    found = re.search(r"smallest 1st-pair drive film over 0\.5 s: (\S+) um", out)
    assert found, out[-2000:]
    assert found.group(1) == f"{fmpy_minimum * 1e6:.2f}", (found.group(1), fmpy_minimum)


def test_the_fmus_documentation_example_runs(fmu_path):
    """documentation/index.html's "Usage with fmpy" block (fmu-build's USAGE_SNIPPET) prints
    the smallest 2nd-pair drive film of a short run: positive and below the pair's 130 µm
    backlash."""
    with zipfile.ZipFile(fmu_path) as z:
        page = z.read("documentation/index.html").decode()
    block = re.search(r"<h2>Usage with fmpy</h2>\n<pre><code>(.*?)</code></pre>", page, flags=re.S)
    assert block, "no usage block in documentation/index.html"
    code = html.unescape(block.group(1))
    assert "'IdleRattle.fmu'" in code
    out = run(code.replace("'IdleRattle.fmu'", repr(str(fmu_path))))
    film = float(out.split()[-1])
    c.physics_check(0.0 < film < 130e-6, f"documentation example printed {film}")
