//! The sparse Jacobian path (SUNDIALS CSC matrix, faer's sparse LU) against the band one, through
//! the library's driver on the paper's long load-unload scene.

use std::path::Path;
use tendon::drive::{run, ModelRun, Status};
use tendon::scene::{JacobianKind, Overrides, Scene};

fn fig6b(jacobian: &str) -> Scene {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fig6b_load_unload_long.toml");
    let overrides = Overrides {
        cells: Some(100),
        rtol: Some(1e-8),
        atol: Some(1e-11),
        jacobian: clap::ValueEnum::from_str(jacobian, false).ok(),
        ..Default::default()
    };
    Scene::from_file(&file, &overrides).expect("valid scene")
}

fn completed<'a>(runs: &'a [ModelRun], name: &str, jacobian: &str) -> &'a ModelRun {
    let m = runs.iter().find(|m| m.model.name() == name).expect("model ran");
    assert_eq!(m.status, Status::Completed, "{name} with the {jacobian} Jacobian failed");
    assert!(m.total.jac_evals > 0 && m.total.lin_setups > 0, "{name}: the linear solver was used");
    m
}

#[test]
fn sparse_and_band_jacobians_give_the_same_load_unload_run() {
    let (band, sparse) = (fig6b("band"), fig6b("sparse"));
    assert_eq!((band.solver().jacobian(), sparse.solver().jacobian()), (JacobianKind::Band, JacobianKind::Sparse));
    let (band_runs, sparse_runs) = (run(&band).models, run(&sparse).models);
    for name in ["FIB", "NH"] {
        let (b, s) = (completed(&band_runs, name, "band"), completed(&sparse_runs, name, "sparse"));
        let (bp, sp) = (b.probes.as_ref().expect("probes"), s.probes.as_ref().expect("probes"));
        assert_eq!(bp.columns(), sp.columns());
        assert_eq!(bp.len(), sp.len());
        assert_eq!(bp.len(), 12 * 3, "every output time at every probe");
        let column = |name: &str| bp.columns().iter().position(|c| c == name);
        let (t, z, phi) = (column("t").unwrap(), column("Z").unwrap(), column("phi").unwrap());
        // The taut fraction is a fibril quantity: NH has none.
        let r_c = column("R_c");
        assert_eq!(r_c.is_some(), name == "FIB");
        let mut worst = (0.0f64, 0.0f64);
        for (rb, rs) in bp.rows().zip(sp.rows()) {
            assert_eq!((rb[t], rb[z]), (rs[t], rs[z]));
            let dphi = (rb[phi] - rs[phi]).abs();
            assert!(dphi < 1e-6, "{name} at t = {}, Z = {}: phi band {} sparse {}", rb[t], rb[z], rb[phi], rs[phi]);
            if let Some(r_c) = r_c {
                let dr = (rb[r_c] - rs[r_c]).abs();
                assert!(dr < 1e-5, "{name} at t = {}, Z = {}: R_c band {} sparse {}", rb[t], rb[z], rb[r_c], rs[r_c]);
                worst.1 = worst.1.max(dr);
            }
            worst.0 = worst.0.max(dphi);
        }
        // The runs are not trivially equal because nothing happened: the load moved the porosity.
        let phis: Vec<f64> = bp.rows().map(|r| r[phi]).collect();
        let spread = phis.iter().cloned().fold(f64::MIN, f64::max) - phis.iter().cloned().fold(f64::MAX, f64::min);
        assert!(spread > 1e-2, "{name}: phi spread {spread}");
        // Both factor the same Jacobians exactly, so IDA takes about the same path; round-off moves
        // its step choices by a few percent (an inexact solve would need many more steps).
        let (nb, ns) = (b.total.steps as f64, s.total.steps as f64);
        assert!((nb - ns).abs() < 0.2 * nb, "{name}: {nb} steps with band, {ns} with sparse");
        eprintln!("{name}: max |d phi| = {:.2e}, max |d R_c| = {:.2e}; steps band {nb}, sparse {ns}", worst.0, worst.1);
    }
}
