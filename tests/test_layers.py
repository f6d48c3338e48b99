"""The layers are a contract (``.importlinter``): the method knows no task, the report never trains, no circles."""

import os

from importlinter.cli import lint_imports

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_import_contracts_hold():
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        code = lint_imports(config_filename=os.path.join(ROOT, ".importlinter"), no_cache=True)
    finally:
        os.chdir(cwd)
    assert code == 0, "an import crosses the layers: run `.venv/bin/lint-imports` for the chain"
