//! Colours: name/hex parsing and R's palettes.

use misc3d_core::color;
use numpy::PyArray2;
use pyo3::prelude::*;

use crate::errors::to_py;

/// Parses colour strings into an `(n, 4)` RGBA float array; `arg` names the argument in errors.
#[pyfunction]
fn parse_colors<'py>(
    py: Python<'py>,
    specs: Vec<String>,
    arg: String,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let arg: &'static str = match arg.as_str() {
        "color" => "color",
        "color2" => "color2",
        "col_mesh" => "col_mesh",
        "col_bg" => "col_bg",
        "col" => "col",
        "col1" => "col1",
        "col2" => "col2",
        _ => "colour",
    };
    let rows = specs
        .iter()
        .map(|s| color::parse_color(s, arg))
        .collect::<Result<Vec<_>, _>>()
        .map_err(to_py)?;
    crate::convert::to_rows(py, rows)
}

/// All colour names known to misc3d.
#[pyfunction]
fn color_names() -> Vec<&'static str> {
    color::color_names()
}

/// One of R's palettes by name.
#[pyfunction]
#[pyo3(signature = (name, n, alpha=None, start=0.3, end=0.9, gamma=2.2))]
fn palette(
    name: &str,
    n: usize,
    alpha: Option<f64>,
    start: f64,
    end: f64,
    gamma: f64,
) -> PyResult<Vec<String>> {
    Ok(match name {
        "heat" => color::heat_colors(n, alpha),
        "terrain" => color::terrain_colors(n, alpha),
        "topo" => color::topo_colors(n, alpha),
        "rainbow" => color::rainbow(n, alpha),
        "cm" => color::cm_colors(n, alpha),
        "gray" => color::gray_colors(n, start, end, gamma, alpha),
        _ => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "name: unknown palette {name:?}"
            )))
        }
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(parse_colors, m)?)?;
    m.add_function(wrap_pyfunction!(color_names, m)?)?;
    m.add_function(wrap_pyfunction!(palette, m)?)?;
    Ok(())
}
