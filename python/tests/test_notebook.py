"""The example notebook, executed as a reader would run it, so that it cannot rot. Its first
run prepares two beds (seconds; it needs nbclient and a kernel), so it is opt-in: SANDBAG_NOTEBOOK=1 (`.ci/run` sets it)."""

import os
import pathlib
import shutil

import pytest

NOTEBOOK = pathlib.Path(__file__).resolve().parents[2] / "examples" / "fig4_fig5.ipynb"


@pytest.mark.skipif(os.environ.get("SANDBAG_NOTEBOOK") != "1",
                    reason="opt-in: SANDBAG_NOTEBOOK=1 (needs nbclient and a Jupyter kernel)")
def test_the_example_notebook_runs_and_draws_fig4_and_fig5(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    work = tmp_path / "nb"
    work.mkdir()
    shutil.copy(NOTEBOOK, work / NOTEBOOK.name)
    nb = nbformat.read(work / NOTEBOOK.name, as_version=4)
    nbclient.NotebookClient(nb, timeout=1800, kernel_name="python3",
                            resources={"metadata": {"path": str(work)}}).execute()
    text = "".join(
        o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
    )
    assert "H = 0.0 cm: max 13.4" in text, text
    assert "H = 0.8 cm" in text and "H = 1.0 cm" in text, text
    png = work / "fig4_fig5.png"
    assert png.is_file() and png.stat().st_size > 10_000
    out = os.environ.get("SANDBAG_NOTEBOOK_OUT")
    if out:
        shutil.copy(png, out)
        nbformat.write(nb, pathlib.Path(out).with_suffix(".ipynb"))


def test_the_stored_notebook_holds_its_outputs():
    # A reader on GitHub sees what it gives without running it: every code cell's output,
    # the figure embedded, the bare plate beside the paper's 13.46 kN.
    import json
    nb = json.loads(NOTEBOOK.read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code and all(c.get("outputs") for c in code)
    kinds = {k for c in code for o in c["outputs"] for k in o.get("data", {})}
    assert "image/png" in kinds
    text = "".join("".join(o.get("text", "")) for c in code for o in c["outputs"])
    assert "H = 0.0 cm: max 13.4" in text and "(paper 13.46 kN)" in text, text
