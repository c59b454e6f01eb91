//! Values across the boundary: actions come in as the bytes of a contiguous float32 array;
//! a batch of transitions goes out as one tuple of bytes columns that the Python layer views
//! with `numpy.frombuffer` (one copy, no per-value conversion):
//! `(obs, reward, terminated, truncated, info)`, where `obs` holds `n × obs_len` float32,
//! `reward` `n` float32, the flags `n` bytes of 0 or 1, and `info` is a list of
//! `(key, dtype, width, column)`: a numpy dtype code (`f4`, `u4`, `?`) with the column's
//! bytes (`n × width` values), or `str` with a list of `n` strings or `None`.

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyList, PyTuple};

use crate::core::Transition;
use crate::error::{Error, Fallible};

/// The float32 values in `bytes` (native byte order).
pub fn floats(bytes: &[u8]) -> Fallible<Vec<f32>> {
    if !bytes.len().is_multiple_of(4) {
        return Err(Error::invalid(format!(
            "{} bytes are not a whole number of float32 values",
            bytes.len()
        )));
    }
    Ok(bytes
        .chunks_exact(4)
        .map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}

/// The bytes of float32 values.
pub fn f32_bytes(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_ne_bytes).collect()
}

/// A numeric info column: its key, dtype code, width and bytes.
fn column<'py>(
    py: Python<'py>,
    key: &str,
    dtype: &str,
    width: usize,
    bytes: Vec<u8>,
) -> PyResult<Bound<'py, PyTuple>> {
    (key, dtype, width, PyBytes::new(py, &bytes)).into_pyobject(py)
}

/// A text info column (`None` where absent).
fn text<'py>(
    py: Python<'py>,
    key: &str,
    values: Vec<Option<String>>,
) -> PyResult<Bound<'py, PyTuple>> {
    (key, "str", 1usize, PyList::new(py, values)?).into_pyobject(py)
}

/// The batch tuple of `transitions`; `names_skill` adds the column of the skill each action
/// named.
pub fn batch<'py>(
    py: Python<'py>,
    transitions: &[Transition],
    names_skill: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let t = transitions;
    let f32s = |f: &dyn Fn(&Transition) -> f32| f32_bytes(t.iter().map(f));
    let obs = f32_bytes(t.iter().flat_map(|x| x.obs.iter().copied()));
    let flags =
        |f: &dyn Fn(&Transition) -> bool| t.iter().map(|x| u8::from(f(x))).collect::<Vec<u8>>();
    let mut info = vec![
        column(py, "progress_m", "f4", 1, f32s(&|x| x.info.progress_m))?,
        column(py, "distance_m", "f4", 1, f32s(&|x| x.info.distance_m))?,
        column(
            py,
            "network_length_m",
            "f4",
            1,
            f32s(&|x| x.info.network_length_m),
        )?,
        column(py, "sim_time_s", "f4", 1, f32s(&|x| x.info.sim_time_s))?,
        column(
            py,
            "steps",
            "u4",
            1,
            t.iter().flat_map(|x| x.info.steps.to_ne_bytes()).collect(),
        )?,
        column(
            py,
            "wheel_forces_n",
            "f4",
            6,
            f32_bytes(t.iter().flat_map(|x| x.info.wheel_forces_n)),
        )?,
        column(
            py,
            "clamped",
            "?",
            2,
            t.iter()
                .flat_map(|x| x.info.clamped.map(u8::from))
                .collect(),
        )?,
        text(
            py,
            "end",
            t.iter()
                .map(|x| x.info.end.map(|e| e.to_string()))
                .collect(),
        )?,
        text(
            py,
            "end_detail",
            t.iter().map(|x| x.info.end_detail.clone()).collect(),
        )?,
    ];
    if names_skill {
        info.push(text(
            py,
            "skill",
            t.iter()
                .map(|x| x.skill.map(|s| s.name().to_string()))
                .collect(),
        )?);
    }
    (
        PyBytes::new(py, &obs),
        PyBytes::new(py, &f32s(&|x| x.reward)),
        PyBytes::new(py, &flags(&|x| x.terminated)),
        PyBytes::new(py, &flags(&|x| x.truncated)),
        PyList::new(py, info)?,
    )
        .into_pyobject(py)
}
