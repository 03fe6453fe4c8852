//! The porosity written at the bone wall Z = 1 is extrapolated from the cell centres; it must stay in
//! the physical range the cells are in. With a nearly absent matrix (E_m = 1e-4 GPa) the loading
//! front arrives at Z = 1 steeply, and the unlimited zero-slope quadratic wrote phi(1) = -6e-6 while
//! every cell was >= 0.

use tendon::scene::{Overrides, Scene};

#[test]
fn the_wall_porosity_stays_nonnegative_as_a_steep_front_arrives() {
    let text = r#"
        models = ["FIB"]
        [material]
        E_m = 1e-4
        [load]
        kind = "constant"
        s_star = 0.069
        t_end = 3.0
        [mesh]
        cells = 400
        [output]
        probes = [0.99875, 1.0]      # the last cell centre and the wall
        probe_fields = ["phi"]
    "#;
    let scene = Scene::from_toml(text, "front.toml", "front", &Overrides::default()).unwrap();
    let results = tendon::run(&scene);
    assert!(results.completed());
    let probes = results.models[0].probes.as_ref().unwrap();
    let (z, phi) = (probes.column("Z").unwrap(), probes.column("phi").unwrap());
    let (mut arrived, mut reached) = (false, 0.0_f64);
    for (pair_z, pair) in z.chunks(2).zip(phi.chunks(2)) {
        assert_eq!(pair_z, [0.99875, 1.0]);
        let (centre, wall) = (pair[0], pair[1]);
        assert!(centre >= 0.0, "a cell went negative under tension: {centre:e}");
        assert!(wall >= 0.0, "phi(1) = {wall:e} with the last centre at {centre:e}");
        arrived |= centre > 0.0 && centre < 1e-4;
        reached = reached.max(wall);
    }
    // The run did pass the front's foot and fill the tendon (phi_ss = 0.0599 for this load).
    assert!(arrived && reached > 0.05, "front arrived: {arrived}, largest phi(1): {reached}");
}
