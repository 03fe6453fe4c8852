//! The stress-law tables of `tendon laws` (the paper's figure 2 and the ds'/dphi figure).

use crate::scene::Laws;
use crate::table::{write_atomic, Table};
use std::path::Path;

/// The columns of `laws.csv`.
pub const LAWS_COLUMNS: [&str; 15] = [
    "label",
    "law",
    "theta_0",
    "c_f",
    "E_m",
    "nu",
    "phi_c",
    "phi",
    "stress",
    "dstress",
    "s_f",
    "s_m",
    "R_c",
    "taut_area_fraction",
    "broken_fraction",
];

/// The rows of `laws.csv` in memory: each row's parameter set label and law name, and the numeric
/// columns (`LAWS_COLUMNS` after those two; NaN where a law has no value, e.g. no fibrils).
#[derive(Debug, Clone)]
pub struct LawRows {
    /// The `label` column.
    pub labels: Vec<String>,
    /// The `law` column.
    pub laws: Vec<&'static str>,
    /// The other columns.
    pub numbers: Table,
}

/// Columns of [`LawRows::numbers`] a law may lack (empty cells in the CSV); the others always hold
/// a number.
const OPTIONAL: [&str; 6] = ["phi_c", "s_f", "s_m", "R_c", "taut_area_fraction", "broken_fraction"];

/// Tabulate phi, s', ds'/dphi and the fibril parts for every parameter set.
pub fn tabulate_laws(laws: &Laws) -> LawRows {
    let mut rows = LawRows {
        labels: Vec::new(),
        laws: Vec::new(),
        numbers: Table::new(LAWS_COLUMNS[2..].iter().map(|c| c.to_string()).collect()),
    };
    for set in &laws.sets {
        let m = &set.material;
        let law = set.model.law(m);
        let phi_c = law.phi_c().unwrap_or(f64::NAN);
        for k in 0..laws.points {
            let phi = laws.phi_min + (laws.phi_max - laws.phi_min) * k as f64 / (laws.points - 1) as f64;
            let (s, ds) = law.stress_and_slope(phi);
            let c = law.components(phi);
            let part = |f: fn(&crate::physics::Components) -> f64| c.as_ref().map_or(f64::NAN, f);
            rows.labels.push(set.label.clone());
            rows.laws.push(set.model.name());
            rows.numbers.push_row(&[
                m.theta_0,
                m.c_f,
                m.e_m,
                m.nu,
                phi_c,
                phi,
                s,
                ds,
                part(|c| c.s_f),
                part(|c| c.s_m),
                part(|c| c.r_c),
                part(|c| c.taut_area),
                part(|c| c.broken),
            ]);
        }
    }
    rows
}

/// Write [`tabulate_laws`] into `path` (CSV); returns the number of rows.
pub fn write_laws(laws: &Laws, path: &Path) -> std::io::Result<usize> {
    let rows = tabulate_laws(laws);
    let optional: Vec<bool> = rows.numbers.columns().iter().map(|c| OPTIONAL.contains(&c.as_str())).collect();
    write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(LAWS_COLUMNS).map_err(std::io::Error::other)?;
        for ((label, law), numbers) in rows.labels.iter().zip(&rows.laws).zip(rows.numbers.rows()) {
            let mut record = vec![label.clone(), law.to_string()];
            record.extend(numbers.iter().zip(&optional).map(|(x, &optional)| {
                if optional && x.is_nan() {
                    String::new()
                } else {
                    format!("{x:?}")
                }
            }));
            csv.write_record(&record).map_err(std::io::Error::other)?;
        }
        csv.flush()
    })?;
    Ok(rows.labels.len())
}
