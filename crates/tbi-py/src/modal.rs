//! Bindings of tbi_core::modal: mode-file reading, the modal bridge and output points.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tbi_core::modal::{
    Component, ModalBridge, ModeFile, Node, NodeSet, OutputPoints, RailLine, SetKind,
    DEFAULT_DAMPING_RATIO,
};

use crate::errors::{guarded, run_detached, to_py};

/// Reads a native mode file; returns its arrays in a dict (the Python side builds a ModeData).
#[pyfunction]
fn read_mode_file<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let file = run_detached(py, move || ModeFile::read(&path))?;
        let (nn, nm, nc) = (file.n_nodes(), file.n_modes(), file.components.len());
        let d = PyDict::new(py);
        d.set_item(
            "node_ids",
            Array1::from_iter(file.nodes.iter().map(|n| n.id)).into_pyarray(py),
        )?;
        let coords: Vec<f64> = file.nodes.iter().flat_map(|n| [n.x, n.y, n.z]).collect();
        d.set_item(
            "coords",
            Array2::from_shape_vec((nn, 3), coords)
                .expect("shape")
                .into_pyarray(py),
        )?;
        d.set_item(
            "frequencies_hz",
            Array1::from(file.frequencies_hz.clone()).into_pyarray(py),
        )?;
        let damping: Vec<f64> = file.damping.iter().map(|z| z.unwrap_or(f64::NAN)).collect();
        d.set_item("damping", Array1::from(damping).into_pyarray(py))?;
        d.set_item(
            "components",
            file.components.iter().map(|c| c.name()).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "shapes",
            Array3::from_shape_vec((nm, nn, nc), file.shapes.clone())
                .expect("shape")
                .into_pyarray(py),
        )?;
        let sets: Vec<(String, &str, Vec<i64>)> = file
            .sets
            .iter()
            .map(|s| (s.name.clone(), s.kind.name(), s.node_ids.clone()))
            .collect();
        d.set_item("sets", sets)?;
        Ok(d)
    })
}

/// Frequencies, damping and rail lines of a bridge, as the integrators see them.
#[pyclass(name = "ModalBridge", module = "tbi._core", frozen)]
pub struct PyModalBridge {
    pub inner: ModalBridge,
}

fn rail_from_arrays(
    name: String,
    x: PyReadonlyArray1<f64>,
    values: PyReadonlyArray2<f64>,
    slopes: Option<PyReadonlyArray2<f64>>,
) -> PyResult<Result<RailLine, tbi_core::Error>> {
    let n_modes = values.as_array().ncols();
    let x = x.as_array().to_vec();
    let values: Vec<f64> = values.as_array().iter().copied().collect();
    let slopes = slopes.map(|s| s.as_array().iter().copied().collect::<Vec<f64>>());
    Ok(RailLine::new(name, x, values, slopes, n_modes))
}

/// One rail line as Python gives it: name, x (n,), values (n, m), slopes (n, m) or None.
type RailArrays<'py> = (
    String,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray2<'py, f64>,
    Option<PyReadonlyArray2<'py, f64>>,
);

/// Mode shapes and their slopes along x, each (len(x), m).
type ShapesAndSlopes<'py> = (
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
);

#[pymethods]
impl PyModalBridge {
    /// ModalBridge(frequencies_hz, damping, rails): rails is a list of
    /// (name, x (n,), values (n, m), slopes (n, m) or None).
    #[new]
    fn new(
        py: Python<'_>,
        frequencies_hz: PyReadonlyArray1<f64>,
        damping: PyReadonlyArray1<f64>,
        rails: Vec<RailArrays<'_>>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let mut lines = Vec::with_capacity(rails.len());
            for (name, x, values, slopes) in rails {
                lines.push(rail_from_arrays(name, x, values, slopes)?.map_err(|e| to_py(py, e))?);
            }
            let inner = ModalBridge::new(
                frequencies_hz.as_array().to_vec(),
                damping.as_array().to_vec(),
                lines,
            )
            .map_err(|e| to_py(py, e))?;
            Ok(PyModalBridge { inner })
        })
    }

    /// A bridge from mode data held in memory (any importer's result): the core extracts the
    /// rail lines from the `rails` sets (name, node ids in increasing x) as it does from a
    /// native mode file. node_ids (n,), coords (n, 3) [m], uz (m, n) vertical shapes, ry (m, n)
    /// rotations about y (the slopes are −ry) or None (finite-difference slopes), damping (m,)
    /// ratios [-]; `source` names the data in messages.
    #[staticmethod]
    #[pyo3(signature = (frequencies_hz, damping, *, node_ids, coords, uz, ry, rails, source))]
    #[allow(clippy::too_many_arguments)]
    fn from_mode_data(
        py: Python<'_>,
        frequencies_hz: PyReadonlyArray1<f64>,
        damping: PyReadonlyArray1<f64>,
        node_ids: Vec<i64>,
        coords: PyReadonlyArray2<f64>,
        uz: PyReadonlyArray2<f64>,
        ry: Option<PyReadonlyArray2<f64>>,
        rails: Vec<(String, Vec<i64>)>,
        source: String,
    ) -> PyResult<Self> {
        guarded(py, || {
            let (coords, uz) = (coords.as_array(), uz.as_array());
            let (nm, nn) = (frequencies_hz.len()?, node_ids.len());
            if coords.shape() != [nn, 3] || uz.shape() != [nm, nn] {
                return Err(PyValueError::new_err(format!(
                    "from_mode_data: coords {:?} and uz {:?} for {nn} nodes and {nm} modes, expected ({nn}, 3) and ({nm}, {nn})",
                    coords.shape(),
                    uz.shape()
                )));
            }
            let ry = ry.map(|r| r.as_array().to_owned());
            if let Some(r) = &ry {
                if r.shape() != [nm, nn] {
                    return Err(PyValueError::new_err(format!(
                        "from_mode_data: ry {:?}, expected ({nm}, {nn})",
                        r.shape()
                    )));
                }
            }
            let nodes = node_ids
                .iter()
                .enumerate()
                .map(|(i, &id)| Node {
                    id,
                    x: coords[(i, 0)],
                    y: coords[(i, 1)],
                    z: coords[(i, 2)],
                })
                .collect();
            let mut components = vec![Component::Uz];
            let mut shapes = Vec::with_capacity(nm * nn * if ry.is_some() { 2 } else { 1 });
            if ry.is_some() {
                components.push(Component::Ry);
            }
            for mode in 0..nm {
                for node in 0..nn {
                    shapes.push(uz[(mode, node)]);
                    if let Some(r) = &ry {
                        shapes.push(r[(mode, node)]);
                    }
                }
            }
            let sets = rails
                .into_iter()
                .map(|(name, node_ids)| NodeSet {
                    name,
                    kind: SetKind::Rail,
                    node_ids,
                    line: 0,
                })
                .collect();
            let damping = damping.as_array().iter().map(|&z| Some(z)).collect();
            let file = ModeFile::from_parts(
                source,
                nodes,
                frequencies_hz.as_array().to_vec(),
                damping,
                components,
                shapes,
                sets,
            )
            .map_err(|e| to_py(py, e))?;
            let has_ry = file.component_index(Component::Ry).is_some();
            let inner = ModalBridge::from_mode_file(&file, DEFAULT_DAMPING_RATIO, has_ry)
                .map_err(|e| to_py(py, e))?;
            Ok(PyModalBridge { inner })
        })
    }

    #[getter]
    fn n_modes(&self, py: Python<'_>) -> PyResult<usize> {
        guarded(py, || Ok(self.inner.n_modes()))
    }

    #[getter]
    fn frequencies_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        guarded(py, || {
            Ok(Array1::from(self.inner.frequencies_hz().to_vec()).into_pyarray(py))
        })
    }

    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        guarded(py, || {
            Ok(Array1::from(self.inner.damping().to_vec()).into_pyarray(py))
        })
    }

    #[getter]
    fn rail_names(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guarded(py, || {
            Ok(self
                .inner
                .rails()
                .iter()
                .map(|r| r.name().to_string())
                .collect())
        })
    }

    /// (x_start, x_end) of a rail line [m].
    fn rail_extent(&self, py: Python<'_>, rail: &str) -> PyResult<(f64, f64)> {
        guarded(py, || {
            let i = self.inner.rail_index(rail).map_err(|e| to_py(py, e))?;
            let r = &self.inner.rails()[i];
            Ok((r.x_start(), r.x_end()))
        })
    }

    fn with_damping(&self, py: Python<'_>, damping: PyReadonlyArray1<f64>) -> PyResult<Self> {
        guarded(py, || {
            let inner = self
                .inner
                .with_damping(damping.as_array().to_vec())
                .map_err(|e| to_py(py, e))?;
            Ok(PyModalBridge { inner })
        })
    }

    fn with_frequencies(
        &self,
        py: Python<'_>,
        frequencies_hz: PyReadonlyArray1<f64>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let inner = self
                .inner
                .with_frequencies(frequencies_hz.as_array().to_vec())
                .map_err(|e| to_py(py, e))?;
            Ok(PyModalBridge { inner })
        })
    }

    fn select_modes(&self, py: Python<'_>, modes: Vec<usize>) -> PyResult<Self> {
        guarded(py, || {
            let inner = self.inner.select_modes(&modes).map_err(|e| to_py(py, e))?;
            Ok(PyModalBridge { inner })
        })
    }

    /// Shapes ψ_j(x) (len(x), m) and slopes dψ_j/dx on a rail line; zero off the line.
    fn rail_shapes<'py>(
        &self,
        py: Python<'py>,
        rail: &str,
        x: PyReadonlyArray1<f64>,
    ) -> PyResult<ShapesAndSlopes<'py>> {
        guarded(py, || {
            let i = self.inner.rail_index(rail).map_err(|e| to_py(py, e))?;
            let r = &self.inner.rails()[i];
            let xs = x.as_array();
            let nm = r.n_modes();
            let values: Vec<f64> = xs.iter().flat_map(|&x| r.shape_at(x)).collect();
            let slopes: Vec<f64> = xs.iter().flat_map(|&x| r.slope_at(x)).collect();
            Ok((
                Array2::from_shape_vec((xs.len(), nm), values)
                    .expect("shape")
                    .into_pyarray(py),
                Array2::from_shape_vec((xs.len(), nm), slopes)
                    .expect("shape")
                    .into_pyarray(py),
            ))
        })
    }
}

/// Output points: labels and (points, modes) vertical shape rows.
#[pyclass(name = "OutputPoints", module = "tbi._core", frozen)]
pub struct PyOutputPoints {
    pub inner: OutputPoints,
}

#[pymethods]
impl PyOutputPoints {
    #[new]
    fn new(py: Python<'_>, labels: Vec<String>, shapes: PyReadonlyArray2<f64>) -> PyResult<Self> {
        guarded(py, || {
            let n_modes = shapes.as_array().ncols();
            let data: Vec<f64> = shapes.as_array().iter().copied().collect();
            let inner = OutputPoints::new(labels, data, n_modes).map_err(|e| to_py(py, e))?;
            Ok(PyOutputPoints { inner })
        })
    }

    #[getter]
    fn labels(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        guarded(py, || Ok(self.inner.labels().to_vec()))
    }

    /// (points, modes) vertical shape rows.
    #[getter]
    fn shapes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        guarded(py, || {
            let (np, nm) = (self.inner.len(), self.inner.n_modes());
            Ok(
                Array2::from_shape_vec((np, nm), self.inner.shapes().to_vec())
                    .expect("shape")
                    .into_pyarray(py),
            )
        })
    }

    fn select_modes(&self, py: Python<'_>, modes: Vec<usize>) -> PyResult<Self> {
        guarded(py, || {
            let inner = self.inner.select_modes(&modes).map_err(|e| to_py(py, e))?;
            Ok(PyOutputPoints { inner })
        })
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_mode_file, m)?)?;
    m.add_class::<PyModalBridge>()?;
    m.add_class::<PyOutputPoints>()?;
    Ok(())
}
