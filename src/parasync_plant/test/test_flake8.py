"""ament_flake8 over this package with its setup.cfg [flake8]: ament's configuration at the project's 120 columns."""
from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

PKG = Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    monkeypatch.chdir(PKG)
    rc, errors = main_with_errors(argv=['--config', 'setup.cfg', '.'])
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
