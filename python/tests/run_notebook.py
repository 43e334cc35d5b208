"""ctest python.notebook: executes a notebook (nbclient, Debian python3-nbclient + python3-ipykernel)
and fails on an error in any cell or when it shows no figure. The executed copy is written beside
the build (argv[2]), never over the source.

    /usr/bin/python3 python/tests/run_notebook.py docs/examples/quickstart.ipynb build/quickstart.ipynb
"""
import os
import sys

import nbformat
from nbclient import NotebookClient


def main(source, executed):
    # ipykernel's debugger otherwise writes a warning about frozen modules into the first cell's output.
    os.environ.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    nb = nbformat.read(source, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": "."}}).execute()
    nbformat.write(nb, executed)
    figures = sum(1 for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                  if "image/png" in o.get("data", {}))
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.get("output_type") == "error"]
    if errors:
        sys.exit(f"{source}: a cell failed: {errors[0].get('ename')}: {errors[0].get('evalue')}")
    if figures < 3:
        sys.exit(f"{source}: {figures} figures in the outputs, expected 3")
    print(f"{source}: executed, {figures} figures -> {executed}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
