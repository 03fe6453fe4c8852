//! Values across the boundary: Python values as TOML (a scenario's keys), TOML values and tables
//! as Python ones.

use crate::input;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use tendon::table::{Column, Table};

/// A Python value as the TOML value of the key `key` (named in the error for a value TOML has no
/// form of). Numbers that are numpy scalars convert too.
pub fn to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    let at = |k: &str| if key.is_empty() { k.to_string() } else { format!("{key}.{k}") };
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|_| input(format!("{key}: {obj} is not allowed: integers must fit in 64 bits")));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.downcast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String =
                k.extract().map_err(|_| input(format!("{}: the keys of a table must be str", display(key))))?;
            let value = to_toml(&v, &at(&k))?;
            table.insert(k, value);
        }
        return Ok(toml::Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() || obj.hasattr("tolist")? {
        // numpy arrays and scalars: their Python form.
        let plain = if obj.hasattr("tolist")? { obj.call_method0("tolist")? } else { obj.clone() };
        if !(plain.is_instance_of::<PyList>() || plain.is_instance_of::<PyTuple>()) {
            return to_toml(&plain, key);
        }
        let items = plain.try_iter()?.map(|item| to_toml(&item?, key)).collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    let type_name = obj.get_type().name().map(|n| n.to_string()).unwrap_or_default();
    Err(input(format!(
        "{}: a value of type {type_name} is not allowed: give a bool, int, float, str, list or dict",
        display(key)
    )))
}

fn display(key: &str) -> &str {
    if key.is_empty() {
        "<dict>"
    } else {
        key
    }
}

/// A TOML value as the Python value it reads as.
pub fn toml_to_py(py: Python<'_>, v: &toml::Value) -> PyResult<PyObject> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Float(x) => x.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any().unbind(),
        toml::Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(toml_to_py(py, item)?)?;
            }
            list.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, item) in t {
                d.set_item(k, toml_to_py(py, item)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A table as {column: numpy array} in column order (a label column as a list of str), each
/// column's values handed over to numpy without a copy.
pub fn table_dict(py: Python<'_>, table: Table) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (name, column) in table.into_columns() {
        match column {
            Column::Numbers(values) => d.set_item(name, PyArray1::from_vec(py, values))?,
            Column::Text(text) => d.set_item(name, text)?,
        }
    }
    Ok(d)
}
