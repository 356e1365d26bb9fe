"""``python -m helpers.course student-kit OUT_DIR``: what a student needs, and nothing more.

The kit mirrors the repository's layout, so that ``helpers.config.REPO_ROOT`` (the folder above
``helpers/``) is the kit's folder and the notebooks find the committed figures and tables there::

    OUT_DIR/
      README.md                 for the student: install, open, fast and full mode, hand in, torch's CPU build
      requirements.txt          -r requirements-student.txt, then -e . (the package from the sources beside it)
      requirements-student.txt  the students' pins, as the repository holds them
      pyproject.toml            the package's metadata only (no test or lint settings)
      LICENSE, LICENSE-CONTENT.md
      helpers/                  the package's sources, less the instructor's modules (INSTRUCTOR_ONLY)
      notebooks/                the student notebooks (nbgrader's release), never notebooks/solutions/
      figures/                  the committed full run's figures (PNG) and tables (CSV, results.md)

The package goes as sources installed in editable mode, not as a wheel: a wheel installs ``helpers``
into site-packages, where the folder above it holds no ``figures/``. The kit is refused if a student
notebook still holds a solution region, or if the students' pins name a developer's tool.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tomllib
from pathlib import Path

from helpers.config import REPO_ROOT

STUDENT_REQUIREMENTS = "requirements-student.txt"
"""The one list of the students' pinned packages; the repository's requirements.txt includes it."""
DEVELOPER_TOOLS = (
    "pytest", "pytest-xdist", "nbmake", "nbstripout", "ruff", "playwright", "nbgrader", "mypy", "pyright",
)
"""Packages a student never needs: a student pin list that names one is refused."""
INSTRUCTOR_ONLY = ("helpers/course", "helpers/exercises.py")
"""Parts of helpers/ the kit leaves out: the instructor's commands and the generation of the student notebooks."""
FIGURE_SUFFIXES = (".png", ".csv", ".md")
"""What the notebooks display from figures/ (the SVGs are for a printed report)."""
SOLUTION_MARKERS = ("### BEGIN SOLUTION", "### END SOLUTION", "BEGIN MARK SCHEME", "BEGIN HIDDEN TESTS")
"""nbgrader's markers: a notebook that holds one is not a student release."""


class KitError(ValueError):
    """The kit cannot be written as asked (the message says why and what to do)."""


def check_out_dir(out: Path, repo: Path = REPO_ROOT) -> Path:
    """``out`` resolved, if it is outside ``repo`` and empty (or absent); else a ``KitError``."""
    out, repo = out.expanduser().resolve(), repo.resolve()
    if out == repo or repo in out.parents:
        raise KitError(f"{out} is inside the repository ({repo}): write the kit to a folder outside it")
    if out.exists() and not out.is_dir():
        raise KitError(f"{out} exists and is not a folder")
    if out.exists() and any(out.iterdir()):
        raise KitError(f"{out} is not empty: give a new or empty folder (the kit never writes over files)")
    return out


def _is_instructor_only(rel: Path) -> bool:
    return any(rel == Path(p) or Path(p) in rel.parents for p in INSTRUCTOR_ONLY)


def package_files(repo: Path = REPO_ROOT) -> list[Path]:
    """The package's sources, relative to ``repo``: every ``.py`` (and ``py.typed``) of helpers/, no cache."""
    found = []
    for path in sorted((repo / "helpers").rglob("*")):
        rel = path.relative_to(repo)
        if path.is_file() and "__pycache__" not in rel.parts and (path.suffix == ".py" or path.name == "py.typed"):
            if not _is_instructor_only(rel):
                found.append(rel)
    if Path("helpers/__init__.py") not in found:
        raise KitError(f"{repo / 'helpers'} holds no package (helpers/__init__.py is missing)")
    return found


def _has_solution_marker(notebook: Path) -> bool:
    cells = json.loads(notebook.read_text())["cells"]
    return any(marker in "".join(cell["source"]) for cell in cells for marker in SOLUTION_MARKERS)


def notebook_files(repo: Path = REPO_ROOT) -> list[Path]:
    """The student notebooks ``notebooks/*.ipynb``, relative to ``repo``; refused if one holds a solution."""
    found = sorted(p.relative_to(repo) for p in (repo / "notebooks").glob("*.ipynb"))
    if not found:
        raise KitError(f"no student notebook in {repo / 'notebooks'}: run `python -m helpers.exercises`")
    leaking = [p.name for p in found if _has_solution_marker(repo / p)]
    if leaking:
        raise KitError(f"{', '.join(leaking)} still hold nbgrader's solution markers: regenerate the student "
                       "notebooks with `python -m helpers.exercises` before making a kit")
    return found


def figure_files(repo: Path = REPO_ROOT) -> list[Path]:
    """The committed figures and tables the notebooks show: ``figures/*`` with a suffix in FIGURE_SUFFIXES."""
    return sorted(p.relative_to(repo) for p in (repo / "figures").iterdir()
                  if p.is_file() and p.suffix in FIGURE_SUFFIXES)


def requirement_names(text: str) -> list[str]:
    """The package names a requirements file pins (``name==1.0`` -> ``name``), options and comments left out."""
    lines = (line.split("#", 1)[0].strip() for line in text.splitlines())
    return [re.split(r"[\s<>=!~;\[]", line, maxsplit=1)[0].lower() for line in lines if line and line[0] != "-"]


def student_requirements(repo: Path = REPO_ROOT) -> str:
    """The text of ``requirements-student.txt``, refused if it names a developer's tool or includes another file."""
    path = repo / STUDENT_REQUIREMENTS
    if not path.exists():
        raise KitError(f"{path} is missing: it holds the students' pinned packages")
    text = path.read_text()
    tools = sorted(set(requirement_names(text)) & set(DEVELOPER_TOOLS))
    if tools:
        raise KitError(f"{STUDENT_REQUIREMENTS} names developers' tools ({', '.join(tools)}): move them to "
                       "requirements.txt")
    if any(line.strip().startswith(("-r", "-e", "-c")) for line in text.splitlines()):
        raise KitError(f"{STUDENT_REQUIREMENTS} must list pins only (no -r, -c or -e line): the kit copies it alone")
    return text


KIT_REQUIREMENTS = """\
# Everything the notebooks need, in one command (inside a fresh virtual environment):
#   pip install -r requirements.txt
# Linux without a GPU: install torch's CPU-only build first (README.md, "Install").
-r requirements-student.txt
# the notebooks' shared package, from the helpers/ folder beside this file
-e .
"""


def _toml_value(value: object) -> str:
    """A string, a list of strings or a flat table of them, as TOML (JSON's quoting is TOML's for these)."""
    if isinstance(value, str | list):
        return json.dumps(value)
    raise KitError(f"pyproject.toml: cannot copy a value of type {type(value).__name__} into the kit")


def kit_pyproject(repo: Path = REPO_ROOT) -> str:
    """The repository's pyproject.toml less its tools' settings: build system, project, package discovery."""
    data = tomllib.loads((repo / "pyproject.toml").read_text())
    tables = {
        "build-system": data["build-system"],
        "project": data["project"],
        "tool.setuptools.packages.find": data["tool"]["setuptools"]["packages"]["find"],
    }
    out = ["# The notebooks' shared package, installed from the sources in helpers/ (pip install -e .)."]
    for name, table in tables.items():
        out += ["", f"[{name}]"] + [f"{key} = {_toml_value(value)}" for key, value in table.items()]
    return "\n".join(out) + "\n"


def supported_pythons(repo: Path = REPO_ROOT) -> list[str]:
    """The Python versions pyproject's classifiers name, e.g. ``["3.11", "3.12", "3.13"]``."""
    classifiers = tomllib.loads((repo / "pyproject.toml").read_text())["project"].get("classifiers", [])
    return [m.group(1) for c in classifiers if (m := re.fullmatch(r"Programming Language :: Python :: (3\.\d+)", c))]


KIT_README = """\
# Policy gradients, by hand and by experiment: the notebooks

Jupyter notebooks on policy-gradient reinforcement learning, in `notebooks/`, numbered in the order
to work through them, on a cart-pole whose action is a force in newtons. Each has exercises to
complete and questions to answer in writing; the package in `helpers/` runs the environment, the
training and the checks.

## Install (once)

Python {versions}. In this folder, make a virtual environment and activate it:

```bash
python3 -m venv .venv && . .venv/bin/activate
```

(Windows: `py -m venv .venv`, then `.venv\\Scripts\\activate`. On Debian or Ubuntu, if `venv` is missing:
`sudo apt install python3-venv`.)

**On Linux without an NVIDIA GPU** (most laptops), first install torch's CPU-only build: pip's
default Linux wheel of torch {torch} brings about 2.5 GB of CUDA libraries the notebooks never use.
On macOS and Windows, skip this step: their default wheel is the CPU build.

```bash
pip install torch=={torch} --index-url https://download.pytorch.org/whl/cpu
```

Then install everything in one command:

```bash
pip install -r requirements.txt
```

To see which torch you have:

```bash
python -c "import torch; print(torch.__version__, torch.version.cuda)"
```

`None` at the end means the CPU-only build (on Linux it prints `{torch}+cpu None`); a CUDA version
in place of `None` (such as `12.8`) means a CUDA build. To change a CUDA build for the CPU one,
delete the `.venv` folder and install again as above. (On Linux, the two install commands in one:
`pip install -r requirements.txt --extra-index-url https://download.pytorch.org/whl/cpu`.)

## Open the notebooks

```bash
jupyter lab notebooks/
```

(In a new terminal, activate the environment first: `. .venv/bin/activate` in this folder.)
Start with `00_cartpole_environment.ipynb`. In each notebook run the cells from the top
(Shift+Enter). An exercise cell says `raise NotImplementedError()` where your code goes;
the cell after it checks your answer and says in one line what is wrong. Until your answer
passes, the notebook goes on with a reference so that the later cells still run. Questions
to answer in writing have a cell that says `YOUR ANSWER HERE`.

## Fast mode and full mode

The notebooks run in **full mode** by default, with the budgets of the class: some training cells
take minutes (notebook 05's longest, over ten minutes). For a quick first pass, start JupyterLab in
**fast mode**:

```bash
PG_MODE=fast jupyter lab notebooks/        # Windows PowerShell: $env:PG_MODE="fast"; jupyter lab notebooks/
```

Fast mode trains with small budgets, so its numbers mean little; where the text quotes numbers,
they are those of the full run in `figures/` (its tables in `figures/results.md`), shown beside
each figure. The first cell of every notebook prints the mode it runs in. Training results are
kept in `.cache/` in this folder, so a second run of a cell is quick.

## Hand in

Hand in the notebook files themselves (`notebooks/NN_name.ipynb`, name unchanged) as your
instructor asks: uploaded to your course's platform, or, on a course JupyterHub, from its
Assignments tab.
Before you do:

- save, then run *Kernel > Restart Kernel and Run All Cells* and see that it runs to the end;
- keep every cell that was there: do not delete or rename the check cells (your work is graded
  by running them again: a deleted check scores zero) or the answer cells;
- write your answers in the cells that say `YOUR ANSWER HERE`, not in new cells.

## What is in this folder

```text
notebooks/                the notebooks you work in
figures/                  the figures and tables of the full run the notebooks show
helpers/                  the notebooks' shared package (installed by requirements.txt)
requirements.txt          what to install: requirements-student.txt, then the package in helpers/
requirements-student.txt  the packages the notebooks need, with their versions pinned
pyproject.toml            the package's name and version
LICENSE, LICENSE-CONTENT.md  MIT for the code, CC BY 4.0 for the text and figures
```
"""


def kit_readme(repo: Path = REPO_ROOT, requirements: str = "") -> str:
    """The student's README, with the supported Pythons and the torch pin of the students' requirements."""
    versions = supported_pythons(repo)
    if not versions:
        raise KitError("pyproject.toml's classifiers name no Python version")
    torch = re.search(r"^torch==(\S+)", requirements, re.M)
    if not torch:
        raise KitError(f"{STUDENT_REQUIREMENTS} pins no torch version (torch==X.Y.Z)")
    listed = ", ".join(versions[:-1]) + f" or {versions[-1]}" if len(versions) > 1 else versions[0]
    return KIT_README.format(versions=listed, torch=torch.group(1))


def build(out: Path, repo: Path = REPO_ROOT) -> list[Path]:
    """Write the student kit into the new or empty folder ``out``; return the files written (relative to it)."""
    out = check_out_dir(out, repo)
    copies = package_files(repo) + notebook_files(repo) + figure_files(repo)
    copies += [Path(name) for name in ("LICENSE", "LICENSE-CONTENT.md") if (repo / name).exists()]
    requirements = student_requirements(repo)
    written = {
        Path("README.md"): kit_readme(repo, requirements),
        Path("requirements.txt"): KIT_REQUIREMENTS,
        Path(STUDENT_REQUIREMENTS): requirements,
        Path("pyproject.toml"): kit_pyproject(repo),
    }
    out.mkdir(parents=True, exist_ok=True)
    for rel in copies:
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(repo / rel, out / rel)
    for rel, text in written.items():
        (out / rel).write_text(text)
    return sorted(copies + list(written))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m helpers.course student-kit",
        description="Write the student kit: the student notebooks, the committed figures and tables, the package's "
                    "sources, the students' pinned requirements and a README. No solved notebook, no written model "
                    "answer or rubric.",
    )
    parser.add_argument("out_dir", type=Path, help="a new or empty folder outside the repository")
    args = parser.parse_args(argv)
    try:
        files = build(args.out_dir)
    except KitError as e:
        print(f"student-kit: {e}", file=sys.stderr)
        return 2
    out = args.out_dir.expanduser().resolve()
    size = sum((out / f).stat().st_size for f in files)
    print(f"wrote the student kit to {out}: {len(files)} files, {size / 1e6:.1f} MB")
    print(f"a student installs it with: cd {out} && pip install -r requirements.txt (see its README.md)")
    return 0
