"""Every kernel is cached and takes its fastmath flags from _kernels/_config.py (never
``fastmath=True``, which would assume no inf/NaN and break the DP's inf sentinels)."""

import importlib
import pkgutil

import pytest
from numba.core.registry import CPUDispatcher

import keyposes._kernels as kernels
from keyposes._kernels._config import FASTMATH, FASTMATH_FINITE, FASTMATH_REDUCE

MODULES = [importlib.import_module(f"keyposes._kernels.{m.name}")
           for m in pkgutil.iter_modules(kernels.__path__) if not m.name.startswith("_")]
DISPATCHERS = [(mod.__name__, name, obj) for mod in MODULES for name, obj in vars(mod).items()
               if isinstance(obj, CPUDispatcher) and obj.__module__ == mod.__name__]


def test_there_are_kernels():
    assert {m.__name__.rsplit(".", 1)[1] for m in MODULES} >= {"table", "dp", "band"}
    assert len(DISPATCHERS) > 20


@pytest.mark.parametrize(("module", "name", "kernel"), DISPATCHERS,
                         ids=[f"{m}.{n}" for m, n, _ in DISPATCHERS])
def test_kernel_is_cached_with_configured_flags(module, name, kernel):
    assert type(kernel._cache).__name__ == "FunctionCache", f"{module}.{name}: cache=True"
    # nogil: a timer thread (the CLI's progress line) keeps ticking while a kernel runs
    assert kernel.targetoptions.get("nogil") is True, f"{module}.{name}: nogil=True"
    fm = kernel.targetoptions.get("fastmath", set())
    assert fm is not True
    assert fm in (set(), FASTMATH, FASTMATH_FINITE, FASTMATH_REDUCE), \
        f"{module}.{name}: fastmath={fm}"
    if fm == FASTMATH_REDUCE:  # only where no other kernel computes the same values
        assert module.endswith(".cubic"), f"{module}.{name}: reassociation"
