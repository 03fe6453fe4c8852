//! The tool owns only what it wrote (run.json, the files its manifest lists, the figures it drew):
//! a rerun keeps everything else in the folder, keeps its figures unless it redraws them, and an
//! interrupted rerun of the same scene never replaces a complete set.

use super::*;

/// Every file under `dir` (figures/ included) and its bytes, by path relative to `dir`.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    walk(dir)
        .into_iter()
        .filter(|p| p.is_file())
        .map(|p| (p.strip_prefix(dir).unwrap().display().to_string(), std::fs::read(&p).unwrap()))
        .collect()
}

/// The user's own files: named like the run's tables, or placed among its figures.
fn add_users_files(out: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::create_dir_all(out.join("figures")).unwrap();
    let mine = [
        ("fib_my_analysis.csv", "a,b\n1,2\n"),
        ("linear_notes.csv", "note\nmine\n"),
        ("figures/probes_annotated.png", "\u{89}PNG my annotations"),
    ];
    for (name, text) in mine {
        std::fs::write(out.join(name), text).unwrap();
    }
    mine.iter().map(|(n, t)| (n.to_string(), t.as_bytes().to_vec())).collect()
}

fn assert_kept(out: &Path, mine: &BTreeMap<String, Vec<u8>>) {
    let now = tree(out);
    for (name, bytes) in mine {
        assert_eq!(now.get(name), Some(bytes), "{name} lost or changed: {:?}", now.keys());
    }
}

#[test]
fn a_rerun_with_or_without_force_keeps_the_users_files() {
    let dir = scratch("own-users");
    let first = write_scene(&dir, "first", &scene(r#"["FIB", "NH"]"#, 50, r#"fields = ["phi"]"#));
    let second = write_scene(&dir, "second", &scene(r#"["FIB"]"#, 60, ""));
    let out = dir.join("out");
    assert_eq!(run(&first, &out, &[]).status.code(), Some(0));
    let mine = add_users_files(&out);
    let o = run(&first, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_kept(&out, &mine);
    let o = run(&second, &out, &["--force"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_kept(&out, &mine);
    // The earlier scene's own tables are gone: only the second's and the user's.
    assert!(!out.join("nh_probes.csv").exists() && !out.join("fib_fields.csv").exists());
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

#[test]
fn a_rerun_without_plot_keeps_the_figures_and_force_drops_only_the_drawn_ones() {
    let dir = scratch("own-figures");
    let first = write_scene(&dir, "first", &scene(r#"["FIB"]"#, 50, r#"fields = ["phi"]"#));
    let second = write_scene(&dir, "second", &scene(r#"["FIB"]"#, 60, ""));
    let out = dir.join("out");
    assert_eq!(run(&first, &out, &["--plot", "--format", "svg"]).status.code(), Some(0));
    let drawn: BTreeMap<String, Vec<u8>> = tree(&out).into_iter().filter(|(n, _)| n.ends_with(".svg")).collect();
    assert!(drawn.contains_key("figures/fib_profiles.svg"), "{:?}", drawn.keys());
    let mine = add_users_files(&out);
    let o = run(&first, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_kept(&out, &drawn);
    assert_kept(&out, &mine);
    // Redrawn: the same names, still there; the user's file beside them.
    assert_eq!(run(&first, &out, &["--plot", "--format", "svg"]).status.code(), Some(0));
    assert_kept(&out, &mine);
    assert!(drawn.keys().all(|n| out.join(n).is_file()));
    // Another scene's set: the figures drawn from the earlier one go, the user's stays.
    let o = run(&second, &out, &["--force"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(drawn.keys().all(|n| !out.join(n).exists()), "{:?}", tree(&out).keys());
    assert_kept(&out, &mine);
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

/// A user's file at a name the run writes, in a folder no run listed it in: refused before the
/// solve, even with --force, and the file kept.
#[test]
fn a_users_file_at_a_name_the_run_writes_is_refused_and_kept() {
    let dir = scratch("own-collision");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("fib_probes.csv"), "mine\n").unwrap();
    for more in [&[][..], &["--force"][..]] {
        let o = run(&file, &out, more);
        assert_eq!(o.status.code(), Some(3), "{more:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("fib_probes.csv"), "{}", stderr(&o));
        assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).is_empty(), "solved first");
        assert_eq!(std::fs::read_to_string(out.join("fib_probes.csv")).unwrap(), "mine\n");
    }
}

#[test]
fn sigint_during_a_rerun_of_the_same_scene_keeps_the_complete_set_and_puts_the_partial_beside_it() {
    let dir = scratch("own-sigint");
    let file = write_scene(&dir, "long", &long_scene());
    let out = dir.join("out");
    let o = run(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mine = add_users_files(&out);
    let before = tree(&out);
    let mut child = spawn(&file, &out, &[]);
    assert!(wait_for(&mut child, || staging_of(&dir, "out").is_some()), "the run ended before it was signalled");
    signal(&child, "INT");
    let o = finish(child);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert_eq!(tree(&out), before, "the complete set was touched");
    assert_kept(&out, &mine);
    let partial = dir.join("out.partial-1");
    assert!(stderr(&o).contains(&partial.display().to_string()), "{}", stderr(&o));
    assert_whole(&partial);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(partial.join("run.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "interrupted");
    // A second interrupted rerun goes beside both, under the next name.
    let mut child = spawn(&file, &out, &[]);
    assert!(wait_for(&mut child, || staging_of(&dir, "out").is_some()));
    signal(&child, "INT");
    let o = finish(child);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(dir.join("out.partial-2").join("run.json").is_file(), "{}", stderr(&o));
    assert_eq!(tree(&out), before);
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

/// `tendon plot` never draws over a file it did not draw: in a folder from an older version (no list
/// of drawn figures) or one whose list does not name the file, a file at a figure's name is the
/// user's, and the plot is refused with exit 3 naming it before any figure is drawn; `--force`
/// draws over it. Figures the list names are redrawn as before.
#[test]
fn plot_refuses_to_draw_over_a_file_it_did_not_draw() {
    let dir = scratch("own-plot");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let out = dir.join("out");
    assert_eq!(run(&file, &out, &[]).status.code(), Some(0));
    let plot = |more: &[&str]| {
        let mut args = vec!["plot", out.to_str().unwrap(), "--figures", "probes", "--format", "svg"];
        args.extend_from_slice(more);
        common::limited(&mut tendon(&args))
    };
    let figures = out.join("figures");
    let mine = b"<svg>my own probes figure</svg>".to_vec();
    for listed in [false, true] {
        std::fs::create_dir_all(&figures).unwrap();
        if listed {
            // A list naming another figure only.
            std::fs::write(figures.join(".tendon-figures"), "profiles.svg\n").unwrap();
        } else {
            let _ = std::fs::remove_file(figures.join(".tendon-figures"));
        }
        std::fs::write(figures.join("probes.svg"), &mine).unwrap();
        let o = plot(&[]);
        assert_eq!(o.status.code(), Some(3), "listed {listed}: {}", stderr(&o));
        assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
        let named = format!("{}: not a figure tendon drew", figures.join("probes.svg").display());
        assert!(stderr(&o).contains(&named) && stderr(&o).contains("--force"), "{}", stderr(&o));
        assert_eq!(std::fs::read(figures.join("probes.svg")).unwrap(), mine, "listed {listed}");
        let o = plot(&["--force"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let drawn = std::fs::read(figures.join("probes.svg")).unwrap();
        assert!(drawn != mine && drawn.starts_with(b"<svg"), "listed {listed}");
        // Now it is tendon's: redrawn without --force.
        assert_eq!(plot(&[]).status.code(), Some(0));
        std::fs::remove_dir_all(&figures).unwrap();
    }
}

#[test]
fn run_plot_over_a_file_it_did_not_draw_is_refused_before_the_solve() {
    let dir = scratch("own-run-plot");
    let file = write_scene(&dir, "s", &scene(r#"["FIB"]"#, 50, ""));
    let out = dir.join("out");
    assert_eq!(run(&file, &out, &[]).status.code(), Some(0));
    let before = std::fs::read(out.join("run.json")).unwrap();
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).unwrap();
    let mine = b"<svg>my own probes figure</svg>".to_vec();
    std::fs::write(figures.join("probes.svg"), &mine).unwrap();
    // Another scene (more cells): the run would replace the set, then refuse to draw.
    let o = run(&file, &out, &["--cells", "60", "--force", "--plot", "--format", "svg"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let named = format!("{}: not a figure tendon drew", figures.join("probes.svg").display());
    assert!(stderr(&o).contains(&named), "{}", stderr(&o));
    assert!(!stderr(&o).contains("wrote"), "refused before the solve and the write: {}", stderr(&o));
    assert_eq!(std::fs::read(out.join("run.json")).unwrap(), before, "the earlier set is untouched");
    assert_eq!(std::fs::read(figures.join("probes.svg")).unwrap(), mine);
}
