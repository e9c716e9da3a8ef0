"""Fast engines: the reference equations compiled with numba (issue 7).

:mod:`.tapmp_engine` runs one TAPMP configuration (``runner.run(cfg, engine='numba')``), :mod:`.batch` many at
once on a thread pool (sweeps). The numpy path (:mod:`parasync_core.plant`, :mod:`parasync_core.control`) stays
the definition; ``tests/test_fast_engine.py`` asserts that these engines reproduce it.

This package imports nothing heavy: numba is imported by the submodules only, so ``import parasync_core`` (and
``parasync_core.fast``) works without loading numba.
"""
