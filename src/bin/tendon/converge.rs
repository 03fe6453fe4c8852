//! `tendon converge`.

use crate::args::ConvergeArgs;
use crate::common::*;
use tendon::scenario::Scenario;
use tendon::scene::Overrides;

pub fn converge(args: ConvergeArgs) -> Result<(), Failure> {
    let overrides = Overrides { atol: args.atol, ..Default::default() };
    let scene = Scenario::from_file(&args.scenario, &overrides).map_err(Failure::of)?.into_scene();
    if scene.models().is_empty() {
        return Err(Failure::input(format!("{}: models: nothing to run", args.scenario.display())));
    }
    let cells = meshes(&args.cells, 2, "the errors and orders come from comparing meshes")?;
    let rtol_list = args.rtol.unwrap_or_else(|| vec![scene.solver().tolerances().rtol]);
    rtols(&rtol_list)?;
    fits_in_memory(&scene, &args.scenario, &cells)?;
    let rows = tendon::analysis::convergence::converge(&scene, &cells, &rtol_list, progress);
    say!("{}", tendon::analysis::convergence::format_rows(&rows).trim_end());
    let dir = out_dir(&args.out, &scene);
    std::fs::create_dir_all(&dir).map_err(|e| Failure::output(format!("cannot create {}: {e}", dir.display())))?;
    let path = dir.join("converge.csv");
    tendon::analysis::convergence::write_rows(&rows, &path)
        .map_err(|e| Failure::output(format!("cannot write {}: {e}", path.display())))?;
    say!("wrote {}", path.display());
    Ok(())
}
