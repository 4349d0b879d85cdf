"""Every entry of the compiled binding `tbi._core` runs inside the panic guard.

The compiled module gives the list of entries (module functions, class methods, static methods,
getters, constructors and slots); the binding's Rust source tells whether each one's body is a
single `guarded(py, ...)` call (tests/rust_entries.py). Both lists must name the same entries, so
an entry the source scan cannot see fails the test as surely as an unguarded one.
"""

from __future__ import annotations

import types
from pathlib import Path

import pytest

from rust_entries import scan_crate, scan_source
from tbi import _core

SRC = Path(__file__).resolve().parents[1] / "crates" / "tbi-py" / "src"

# Class attributes PyO3 adds that are not code of the binding.
_NOT_ENTRIES = {"__doc__", "__module__", "__dict__", "__weakref__"}


def runtime_entries() -> set[str]:
    """Qualified names of every callable the compiled module exposes (aliases once)."""
    names: set[str] = set()
    for value in vars(_core).values():
        if isinstance(value, types.BuiltinFunctionType):
            names.add(value.__name__)
        elif isinstance(value, type) and value.__module__ == "tbi._core":
            for attr in vars(value):
                if attr not in _NOT_ENTRIES:
                    names.add(f"{value.__name__}.{attr}")
    return names


def test_every_entry_of_the_compiled_module_is_in_the_source_scan():
    scanned = {e.qualname for e in scan_crate(SRC)}
    runtime = runtime_entries()
    assert runtime, "no entries found in tbi._core"
    assert runtime - scanned == set(), "entries of tbi._core the source scan did not find"
    assert scanned - runtime == set(), "entries in the source that tbi._core lacks (rebuild it?)"


def test_every_entry_runs_inside_the_panic_guard():
    unguarded = [f"{e.qualname} ({e.file}:{e.line})" for e in scan_crate(SRC) if not e.guarded]
    assert unguarded == [], "binding entries whose body is not one guarded(py, ...) call"


# The scanner itself: it must see an unguarded entry, whatever its form.
_UNGUARDED = '''
#[pyclass(name = "Thing", module = "tbi._core", frozen)]
pub struct PyThing { inner: u8 }

/// Says "{" and '}' in its docs.
#[pyfunction]
#[pyo3(name = "renamed")]
fn free(py: Python<'_>, s: &str) -> PyResult<usize> {
    let _ = ('{', "}", r#"{"#);
    guarded(py, || Ok(s.len()))?;
    Ok(s.len())
}

#[pyfunction]
fn ok(py: Python<'_>) -> PyResult<u8> {
    guarded(py, || Ok(format!("{}", '}').len() as u8))
}

#[pymethods]
impl PyThing {
    #[new]
    fn new(py: Python<'_>) -> PyResult<Self> { guarded(py, || Ok(PyThing { inner: 0 })) }
    #[getter]
    fn inner(&self) -> u8 { self.inner }
    #[staticmethod]
    fn make(py: Python<'_>) -> PyResult<Self> { run_detached(py, || Ok(PyThing { inner: 1 })) }
}
'''


def test_the_scanner_finds_unguarded_entries_of_every_kind():
    entries, classes = scan_source(_UNGUARDED)
    assert classes == {"PyThing": "Thing"}
    found = {e.name if not e.owner else f"{classes[e.owner]}.{e.name}": e.guarded for e in entries}
    assert found == {
        "renamed": False,  # guarded, but not the whole body
        "ok": True,
        "Thing.__new__": True,
        "Thing.inner": False,  # a getter without a guard
        "Thing.make": False,  # run_detached guards only its closure
    }


@pytest.mark.parametrize("detached", [False, True])
def test_a_panic_inside_the_guard_is_a_named_error(detached):
    from tbi.errors import SimulationError

    with pytest.raises(SimulationError, match="internal error in tbi-core"):
        _core._panic_inside_guard(detached)


def test_the_scanner_names_renamed_functions_and_generated_field_getters():
    src = '''
#[pyclass(name = "Out", module = "tbi._core", frozen)]
pub struct PyOut {
    #[pyo3(get)]
    pub dt: f64,
    #[pyo3(get, name = "steps")]
    n_steps: usize,
    hidden: u8,
}

#[pyfunction(name = "simulate")]
fn simulate_py(py: Python<'_>) -> PyResult<u8> {
    Ok(1)
}
'''
    entries, classes = scan_source(src)
    by_name = {e.qualname: e for e in entries}
    assert classes == {"PyOut": "Out"}
    assert set(by_name) == {"PyOut.dt", "PyOut.steps", "simulate"}
    assert by_name["PyOut.dt"].guarded and by_name["PyOut.steps"].guarded  # generated, no body
    assert not by_name["simulate"].guarded
