"""The suite's markers name real modules, so a renamed graph test cannot slip into the fast subset unnoticed."""
from conftest import MARKED, ROOT


def test_every_marked_module_exists():
    modules = {p.stem for p in (ROOT / 'tests').glob('test_*.py')}
    assert sorted(m for ms in MARKED.values() for m in ms if m not in modules) == []


def test_no_module_is_both_graph_and_slow():
    assert MARKED['graph'] & MARKED['slow'] == set()
