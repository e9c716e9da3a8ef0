"""ament_pep257 over this package: the ament convention, and setup.cfg's [pydocstyle] add-ignore (README "Lint")."""
import configparser
from pathlib import Path

from ament_pep257.main import main
import pytest

PKG = Path(__file__).resolve().parents[1]


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    cfg = configparser.ConfigParser()
    cfg.read(PKG / 'setup.cfg')
    monkeypatch.chdir(PKG)
    assert main(argv=['.', '--add-ignore', *cfg['pydocstyle']['add-ignore'].split(',')]) == 0, \
        'Found code style errors / warnings'
