//! `tendon crosscheck`.

use crate::args::CrosscheckArgs;
use crate::common::*;
use tendon::scenario::Scenario;

pub fn crosscheck(args: CrosscheckArgs) -> Result<(), Failure> {
    let scene = Scenario::from_file(&args.scenario, &args.solver.overrides()).map_err(Failure::of)?.into_scene();
    if scene.models().is_empty() {
        return Err(Failure::input(format!("{}: models: nothing to run", args.scenario.display())));
    }
    positive("--factor", args.factor, "multiple of the tolerances")?;
    if let Some(tol) = args.tol {
        positive("--tol", tol, "absolute difference")?;
    }
    let check = tendon::analysis::crosscheck::crosscheck(&scene, args.factor, args.tol, progress);
    say!("{}", tendon::analysis::crosscheck::format_report(&check).trim_end());
    if check.passes() {
        Ok(())
    } else {
        Err(Failure { code: EXIT_SOLVER, message: "the solver paths disagree (or one failed)".into() })
    }
}
