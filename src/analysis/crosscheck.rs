//! Solve one scene by every solver path (IDA/CVODE x band/sparse) and measure how far apart they are.

use crate::drive::{run, Results, Status};
use crate::scene::{JacobianKind, Method, Scene};
use crate::table::Table;

/// Every path the crate offers.
pub const PATHS: [(Method, JacobianKind); 4] = [
    (Method::Ida, JacobianKind::Band),
    (Method::Ida, JacobianKind::Sparse),
    (Method::Cvode, JacobianKind::Band),
    (Method::Cvode, JacobianKind::Sparse),
];

/// One path's run.
pub struct PathRun {
    /// The integrator.
    pub method: Method,
    /// The Jacobian's storage and linear solver.
    pub jacobian: JacobianKind,
    /// What it computed.
    pub results: Results,
}

impl PathRun {
    /// `method/jacobian`, as the report names the path.
    pub fn label(&self) -> String {
        format!("{}/{}", self.method.name(), self.jacobian.name())
    }
}

/// The largest difference of one output column between a path and the first path.
#[derive(Debug, Clone)]
pub struct Difference {
    /// The stress law's name.
    pub model: &'static str,
    /// "fields", "probes" or "averages".
    pub table: &'static str,
    /// The column.
    pub column: String,
    /// The path, as [`PathRun::label`] names it.
    pub path: String,
    /// The largest absolute difference from the first path.
    pub max_abs: f64,
    /// The tolerance the difference is held to.
    pub allowed: f64,
}

/// The four paths' runs of one scene and their differences.
pub struct Crosscheck {
    /// One run per path, the first the reference.
    pub runs: Vec<PathRun>,
    /// Every path's differences from the first, per model and column.
    pub differences: Vec<Difference>,
}

impl Crosscheck {
    /// All paths completed and no difference exceeds its allowance.
    pub fn passes(&self) -> bool {
        self.runs.iter().all(|r| r.results.completed()) && self.differences.iter().all(|d| d.max_abs <= d.allowed)
    }
}

/// Run `scene` by every path; differences are taken against the first path, column by column, and
/// allowed `factor * (rtol * max|column| + atol)` unless `tol` fixes an absolute bound.
pub fn crosscheck(scene: &Scene, factor: f64, tol: Option<f64>, mut progress: impl FnMut(&str)) -> Crosscheck {
    let runs: Vec<PathRun> = PATHS
        .iter()
        .map(|&(method, jacobian)| {
            let mut s = scene.clone();
            s.solver.method = method;
            s.solver.jacobian = jacobian;
            let run = PathRun { method, jacobian, results: run(&s) };
            progress(&run.label());
            run
        })
        .collect();
    let (rtol, atol) = (scene.solver.tolerances.rtol, scene.solver.tolerances.atol);
    let mut differences = Vec::new();
    let reference = &runs[0];
    for other in &runs[1..] {
        for (m_ref, m_other) in reference.results.models.iter().zip(&other.results.models) {
            if m_ref.status != Status::Completed || m_other.status != Status::Completed {
                continue;
            }
            let tables = [
                ("fields", &m_ref.fields, &m_other.fields),
                ("probes", &m_ref.probes, &m_other.probes),
                ("averages", &m_ref.averages, &m_other.averages),
            ];
            for (table, a, b) in tables {
                let (Some(a), Some(b)) = (a, b) else { continue };
                for (column, max_abs, scale) in column_differences(a, b) {
                    let allowed = tol.unwrap_or(factor * (rtol * scale + atol));
                    differences.push(Difference {
                        model: m_ref.model.name(),
                        table,
                        column,
                        path: other.label(),
                        max_abs,
                        allowed,
                    });
                }
            }
        }
    }
    Crosscheck { runs, differences }
}

/// (column, max |a - b|, max |a|) for every quantity column (not t, Z) of two tables of one shape.
fn column_differences(a: &Table, b: &Table) -> Vec<(String, f64, f64)> {
    a.columns()
        .iter()
        .enumerate()
        .filter(|(_, c)| *c != "t" && *c != "Z")
        .map(|(k, c)| {
            let (mut diff, mut scale) = (0.0_f64, 0.0_f64);
            let (Some(ca), Some(cb)) = (a.column_at(k), b.column_at(k)) else { return (c.clone(), f64::INFINITY, 0.0) };
            if ca.len() != cb.len() {
                diff = f64::INFINITY;
            }
            for (x, y) in ca.iter().zip(cb) {
                diff = diff.max((x - y).abs());
                scale = scale.max(x.abs());
                if !(x.is_finite() && y.is_finite()) {
                    diff = f64::INFINITY;
                }
            }
            (c.clone(), diff, scale)
        })
        .collect()
}

/// The table the command prints: each path's statistics and time, then each difference.
pub fn format_report(check: &Crosscheck) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "{:<12} {:<7} {:>8} {:>9} {:>6} {:>7} {:>9}  status\n",
        "path", "model", "steps", "rhs", "jac", "setups", "wall s"
    ));
    for r in &check.runs {
        for m in &r.results.models {
            let s = &m.total;
            let status = match &m.status {
                Status::Completed => "ok".to_string(),
                Status::Failed { t_reached, error } => format!("failed at t = {t_reached}: {error}"),
            };
            out.push_str(&format!(
                "{:<12} {:<7} {:>8} {:>9} {:>6} {:>7} {:>9.4}  {status}\n",
                r.label(),
                m.model.name(),
                s.steps,
                s.rhs_evals,
                s.jac_evals,
                s.lin_setups,
                m.wall_seconds
            ));
        }
    }
    let first = check.runs.first().map(|r| r.label()).unwrap_or_default();
    out.push_str(&format!("\nlargest differences against {first}:\n"));
    out.push_str(&format!(
        "{:<12} {:<7} {:<9} {:<8} {:>11} {:>11}  verdict\n",
        "path", "model", "file", "column", "max abs", "allowed"
    ));
    for d in &check.differences {
        let verdict = if d.max_abs <= d.allowed { "ok" } else { "FAIL" };
        out.push_str(&format!(
            "{:<12} {:<7} {:<9} {:<8} {:>11.3e} {:>11.3e}  {verdict}\n",
            d.path, d.model, d.table, d.column, d.max_abs, d.allowed
        ));
    }
    out
}
