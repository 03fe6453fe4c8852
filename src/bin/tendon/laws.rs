//! `tendon laws`.

use crate::args::LawsArgs;
use crate::common::*;
use tendon::output;
use tendon::scenario::Scenario;
use tendon::scene::Overrides;

pub fn laws(args: LawsArgs) -> Result<(), Failure> {
    let scenario = Scenario::from_file(&args.scenario, &Overrides::default()).map_err(Failure::of)?;
    let scene = scenario.scene();
    let Some(laws) = scene.laws() else {
        return Err(Failure::input(format!(
            "{}: [laws]: missing: this scenario has no [laws] section to tabulate",
            args.scenario.display()
        )));
    };
    let dir = out_dir(&args.out, scene);
    std::fs::create_dir_all(&dir).map_err(|e| Failure::output(format!("cannot create {}: {e}", dir.display())))?;
    let path = dir.join("laws.csv");
    let rows = output::write_laws(laws, &path)
        .map_err(|e| Failure::output(format!("cannot write {}: {e}", path.display())))?;
    say!("wrote {rows} rows for {} parameter sets to {}", laws.sets().len(), path.display());
    if args.plot {
        draw(&dir, args.format, scenario.plot())?;
    }
    Ok(())
}
