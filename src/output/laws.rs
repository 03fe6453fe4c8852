//! The stress-law tables of `tendon laws` (the paper's figure 2 and the ds'/dphi figure).

use crate::scene::Laws;
use crate::table::write_atomic;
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

/// Tabulate phi, s', ds'/dphi and the fibril parts for every parameter set into `path` (CSV).
pub fn write_laws(laws: &Laws, path: &Path) -> std::io::Result<usize> {
    let mut rows = 0;
    write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        csv.write_record(LAWS_COLUMNS).map_err(std::io::Error::other)?;
        for set in &laws.sets {
            let m = &set.material;
            let law = set.model.law(m);
            let phi_c = law.phi_c();
            for k in 0..laws.points {
                let phi = laws.phi_min + (laws.phi_max - laws.phi_min) * k as f64 / (laws.points - 1) as f64;
                let (s, ds) = law.stress_and_slope(phi);
                let c = law.components(phi);
                let opt = |v: Option<f64>| v.map(|x| format!("{x:?}")).unwrap_or_default();
                let record = [
                    set.label.clone(),
                    set.model.name().to_string(),
                    format!("{:?}", m.theta_0),
                    format!("{:?}", m.c_f),
                    format!("{:?}", m.e_m),
                    format!("{:?}", m.nu),
                    opt(phi_c),
                    format!("{phi:?}"),
                    format!("{s:?}"),
                    format!("{ds:?}"),
                    opt(c.map(|c| c.s_f)),
                    opt(c.map(|c| c.s_m)),
                    opt(c.map(|c| c.r_c)),
                    opt(c.map(|c| c.taut_area)),
                    opt(c.map(|c| c.broken)),
                ];
                csv.write_record(&record).map_err(std::io::Error::other)?;
                rows += 1;
            }
        }
        csv.flush()
    })?;
    Ok(rows)
}
