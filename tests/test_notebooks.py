"""The notebooks' sources: each ``notebooks/0N_name.py`` (jupytext py:percent) and its paired ``.ipynb`` hold the
same cells; every notebook has exactly one papermill parameters cell and no science of its own (no ``def``, no
regular expressions: computations live in tested swimlib functions)."""
import ast
import re
import shutil
from pathlib import Path

import jupytext
import jupytext.cli
import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(NOTEBOOKS.glob("0*.py"))
#: notebooks 01-04 together, code lines (the cells call, tabulate and plot); 05 and 06 came later with 95 more
MAX_CODE_LINES = 400


def cells(nb):
    return [(c.cell_type, c.source.strip()) for c in nb.cells]


def code_cells(path):
    return [c for c in jupytext.read(path).cells if c.cell_type == "code"]


def test_every_notebook_has_a_source():
    assert len(SOURCES) >= 4, SOURCES
    for ipynb in NOTEBOOKS.glob("0*.ipynb"):
        assert ipynb.with_suffix(".py").exists(), f"{ipynb.name} has no paired .py source"


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.name)
def test_source_and_notebook_agree(source):
    ipynb = source.with_suffix(".ipynb")
    assert ipynb.exists(), f"{ipynb.name} missing: run `jupytext --sync {source.relative_to(NOTEBOOKS.parent)}`"
    py_cells, nb_cells = cells(jupytext.read(source)), cells(nbformat.read(ipynb, as_version=4))
    assert len(py_cells) == len(nb_cells), f"{source.name}: {len(py_cells)} cells, {ipynb.name}: {len(nb_cells)}"
    for k, (a, b) in enumerate(zip(py_cells, nb_cells)):
        assert a == b, f"cell {k} of {source.name} differs from {ipynb.name}: run `jupytext --sync {source}`"


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.name)
def test_one_parameters_cell_and_no_science_in_cells(source):
    code = code_cells(source)
    tagged = [c for c in code if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1, f"{source.name}: {len(tagged)} parameters cells"
    for k, cell in enumerate(code):
        src = "\n".join(line for line in cell.source.splitlines() if not line.lstrip().startswith(("%", "!")))
        tree = ast.parse(src)
        defs = [n.name for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]
        lambdas = [n for n in ast.walk(tree) if isinstance(n, ast.Lambda)]
        assert not defs and not lambdas, f"{source.name} cell {k} defines {defs or 'a lambda'}: move it to swimlib"
        imports = {a.name for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))
                   for a in (n.names if isinstance(n, ast.Import) else [ast.alias(n.module or "")])}
        assert not imports & {"re", "regex"}, f"{source.name} cell {k} uses regular expressions"


def test_notebooks_are_short():
    lines = {p.name: sum(len(c.source.splitlines()) for c in code_cells(p)) for p in SOURCES if p.name < "05"}
    assert sum(lines.values()) <= MAX_CODE_LINES, lines


def test_a_two_line_edit_changes_only_that_cell(tmp_path):
    """jupytext --sync keeps the ids (and outputs) of the paired notebook's unchanged cells."""
    source = SOURCES[0]
    py, ipynb = tmp_path / source.name, tmp_path / source.with_suffix(".ipynb").name
    shutil.copy(source, py)
    shutil.copy(source.with_suffix(".ipynb"), ipynb)
    shutil.copy(NOTEBOOKS / "jupytext.toml", tmp_path / "jupytext.toml")
    before = nbformat.read(ipynb, as_version=4)
    text = py.read_text()
    marker = re.search(r"^# %% tags=\[\"parameters\"\]\n", text, re.M).end()
    py.write_text(text[:marker] + "# an edit\n# of two lines\n" + text[marker:])
    jupytext.cli.jupytext(["--sync", "--quiet", str(py)])
    after = nbformat.read(ipynb, as_version=4)
    assert [c.id for c in after.cells] == [c.id for c in before.cells]
    changed = [k for k, (a, b) in enumerate(zip(before.cells, after.cells)) if a != b]
    parameters = next(k for k, c in enumerate(before.cells) if "parameters" in c.metadata.get("tags", []))
    assert changed == [parameters]
    assert after.cells[parameters].source.startswith("# an edit\n# of two lines\n")
