//! `tendon bench`.

use crate::args::BenchArgs;
use crate::common::*;
use std::path::Path;
use tendon::scenario::Scenario;
use tendon::scene::Overrides;

pub fn bench(args: BenchArgs) -> Result<(), Failure> {
    use crate::peers::{self, Peer};
    use tendon::analysis::bench as b;
    let scene = Scenario::from_file(&args.scenario, &Overrides::default()).map_err(Failure::of)?.into_scene();
    if scene.models().is_empty() {
        return Err(Failure::input(format!("{}: models: nothing to run", args.scenario.display())));
    }
    let cells = meshes(&args.cells, 1, "a mesh to run")?;
    fits_in_memory(&scene, &args.scenario, &cells)?;
    rtols(&args.rtol)?;
    if args.repeat < 1 {
        return Err(Failure::input(format!(
            "--repeat: {} is not allowed: run each configuration at least once",
            args.repeat
        )));
    }
    let repeat = args.repeat as usize;
    positive("--target", args.target, "error")?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::output(format!("cannot create {}: {e}", args.out.display())))?;
    let (finest, tightest) =
        (*cells.iter().max().unwrap_or(&400), args.rtol.iter().copied().fold(f64::INFINITY, f64::min));
    let mut rows = Vec::new();
    let peers = match (args.no_peers, b::peers_unsupported(&scene)) {
        (true, _) => Vec::new(),
        (false, Some(reason)) => {
            say!("peers skipped: {reason}");
            Vec::new()
        }
        (false, None) => {
            let optimised =
                peers::OptimisedPeer { cache: Path::new("target/sundials-opt"), build: args.optimised_peer };
            peers::prepare_peers(Path::new("bench/peers"), &args.out, &optimised, progress)
        }
    };
    for &model in scene.models() {
        let failed = |what: &str| Failure { code: EXIT_SOLVER, message: format!("the {} {what} failed", model.name()) };
        let continuum = b::continuum(&scene, model, finest, tightest / 100.0, &args.out)
            .ok_or_else(|| failed("continuum reference run"))?;
        progress(&format!("{} continuum reference", model.name()));
        let meshes = cells
            .iter()
            .map(|&n| {
                b::reference(&scene, model, n, tightest / 100.0, &args.out).ok_or_else(|| failed("reference run"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        say!(
            "{} continuum (reference run at {} cells, rtol {:e}): R_c(1, t_end) = {} +- {}, phi within {}",
            model.name(),
            continuum.cells,
            continuum.rtol,
            continuum.r_c_end.map_or("-".into(), |v| format!("{v:.10}")),
            continuum.r_c_end_err.map_or("-".into(), |v| format!("{v:.1e}")),
            continuum.phi_err.map_or("-".into(), |v| format!("{v:.1e}"))
        );
        let references = b::References { continuum: &continuum, meshes: &meshes };
        rows.extend(b::bench_paths(&scene, model, &cells, &args.rtol, repeat, &references, progress));
        if !model.spec().bench_peers {
            continue;
        }
        let ratio = scene.solver().tolerances().atol / scene.solver().tolerances().rtol;
        for peer in &peers {
            match peer {
                Peer::Skipped { name, reason } => say!("peer skipped: {name}: {reason}"),
                Peer::Ready { name, prefix, suffix, profile_flag } => {
                    for &n in &cells {
                        for &rtol in &args.rtol {
                            let spec = (prefix.as_slice(), suffix.as_slice(), *profile_flag);
                            match peers::bench_peer(name, spec, n, rtol, rtol * ratio, repeat, &references, &args.out) {
                                Ok(row) => rows.push(row),
                                Err(message) => say!("peer run skipped: {message}"),
                            }
                            progress(&format!("{name} {n} cells rtol {rtol:e}"));
                        }
                    }
                }
            }
        }
    }
    // The floor: each kernel of a step timed alone, at the bench's meshes and at 400 and 6,400 cells.
    let mut floor_cells = cells.clone();
    floor_cells.extend([400, 6400]);
    floor_cells.sort_unstable();
    floor_cells.dedup();
    for &model in scene.models() {
        let mut floors = Vec::new();
        for &n in &floor_cells {
            match b::floor(&scene, model, n) {
                Ok(f) => floors.push(f),
                Err(message) => say!("{} floor at {n} cells skipped: {message}", model.name()),
            }
            progress(&format!("{} floor {n} cells", model.name()));
        }
        for row in rows.iter_mut().filter(|r| r.model == model.name()) {
            row.floor_per_step = floors.iter().find(|f| f.cells == row.cells).and_then(|f| f.per_step(row));
        }
        say!("{} floor: the kernels of one step, each timed alone (microseconds, fastest of 5 batches):", model.name());
        say!("{}\n", b::format_floors(&floors).trim_end());
    }
    say!("{}", b::format_rows(&rows).trim_end());
    for measure in b::Measure::ALL {
        say!("\nby the {}:", measure.describe());
        say!("{}", b::target_report(&rows, &cells, args.target, measure).trim_end());
    }
    say!("\nwhat outputs cost (median of {repeat}):");
    for (label, wall, steps) in b::output_cost(&scene, repeat) {
        say!("  {label}: {wall:.4} s, {steps} steps");
    }
    let csv = args.out.join("bench.csv");
    b::write_rows(&rows, &csv).map_err(|e| Failure::output(format!("cannot write {}: {e}", csv.display())))?;
    let phases_csv = args.out.join("bench_phases.csv");
    b::write_phases(&rows, &phases_csv)
        .map_err(|e| Failure::output(format!("cannot write {}: {e}", phases_csv.display())))?;
    for (&model, measure) in scene.models().iter().flat_map(|m| b::Measure::ALL.map(|measure| (m, measure))) {
        let series = b::work_precision_series(&rows, model, scene.material(), measure);
        let what = match (model.has_fibrils(scene.material()), measure) {
            (true, b::Measure::Total) => "error in R_c(1, t_end) against the continuum",
            (true, b::Measure::Time) => "time error in R_c(1, t_end) (same mesh, tight rtol)",
            (false, b::Measure::Total) => "max error in phi(Z, t_end) against the continuum",
            (false, b::Measure::Time) => "max time error in phi(Z, t_end) (same mesh, tight rtol)",
        };
        let svg = args.out.join(format!("work_precision_{}{}.svg", model.file_prefix(), measure.file_suffix()));
        tendon::plot::work_precision_svg(&svg, &format!("{}: {}", model.name(), scene.name()), what, &series)
            .map_err(Failure::of)?;
    }
    say!(
        "\nwrote {}, {} and work_precision_*.svg (command: tendon bench {})",
        csv.display(),
        phases_csv.display(),
        std::env::args().skip(2).collect::<Vec<_>>().join(" ")
    );
    Ok(())
}
