//! `tendon plot`.

use crate::args::PlotArgs;
use crate::common::*;

pub fn plot(args: PlotArgs) -> Result<(), Failure> {
    if let Some(dir) = args.dirs.iter().find(|d| !d.is_dir()) {
        return Err(Failure::input(format!("{}: not a folder of results", dir.display())));
    }
    let Some(out) = args.out.clone().or_else(|| tendon::plot::default_out(&args.dirs)) else {
        return Err(Failure::input("--out: needed to overlay several folders (where the figures go)".to_string()));
    };
    let written = tendon::plot::plot_runs(&args.dirs, &out, args.format, args.figures.as_deref(), None, args.force)
        .map_err(Failure::of)?;
    if written.is_empty() {
        let dir = &args.dirs[0];
        return Err(Failure::input(if dir.join("sweep.json").is_file() {
            format!(
                "{}: a sweep folder without per-scene results (scenes/): rerun the sweep with --keep all to draw its scenes",
                dir.display()
            )
        } else {
            format!("{}: nothing to draw: no result tables, run.json or laws.csv a figure is drawn from", dir.display())
        }));
    }
    say!("drew {} figures in {}", written.len(), out.display());
    Ok(())
}
